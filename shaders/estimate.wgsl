// The adaptive law's payload estimate (MODEL.md 10.3). Mirrors core/src/physics/estimate.rs
// (payload_regressor, payload_update).

// The payload's regressor Y = J_P^T (J_P a + J_P_dot q_dot + g (0, 1)) (N m/kg) at the
// dynamics' state and joint accelerations a.
fn payload_regressor(dy: Dynamics, a: vec2<f32>, g: f32) -> vec2<f32> {
    let p_ddot = dy.jp * a + dy.jp_dot_q_dot;
    return transpose(dy.jp) * vec2<f32>(p_ddot.x, p_ddot.y + g);
}

// The estimate m^ (kg) after one control period ts of m^_dot = -gamma Y^T D^^-1 s,
// s = e_dot + psi e, psi = min(Kp / Kd, Kd / 2) per joint, projected onto [0, payload_max].
fn payload_update(kp: vec2<f32>, kd: vec2<f32>, gamma: f32, payload_max: f32, dy: Dynamics, m_hat: f32, y: vec2<f32>, e: vec2<f32>, e_dot: vec2<f32>, ts: f32) -> f32 {
    let psi = min(kp / kd, kd * 0.5);
    let s = e_dot + psi * e;
    let d_hat = dy.d + (transpose(dy.jp) * dy.jp) * m_hat;
    let rate = -(gamma * dot(y, solve2(d_hat, s)));
    return min(max(m_hat + rate * ts, 0.0), payload_max);
}

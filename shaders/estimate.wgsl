// The adaptive law's payload estimate (MODEL.md 10.3). Mirrors core/src/physics/estimate.rs
// (payload_regressor, payload_rate, estimated_inertia, payload_update, projected_estimate,
// projected_rate).

// The payload's regressor Y = J_P^T (J_P a + J_P_dot q_dot + g (0, 1)) (N m/kg) at the
// dynamics' state and joint accelerations a.
fn payload_regressor(dy: Dynamics, a: vec2<f32>, g: f32) -> vec2<f32> {
    let p_ddot = dy.jp * a + dy.jp_dot_q_dot;
    return transpose(dy.jp) * vec2<f32>(p_ddot.x, p_ddot.y + g);
}

// The estimate's rate m^_dot = -gamma Y^T D^^-1 s (kg/s) before the projection,
// s = e_dot + psi e, psi = min(Kp / Kd, Kd / 2) per joint.
fn payload_rate(kp: vec2<f32>, kd: vec2<f32>, gamma: f32, dy: Dynamics, m_hat: f32, y: vec2<f32>, e: vec2<f32>, e_dot: vec2<f32>) -> f32 {
    let psi = min(kp / kd, kd * 0.5);
    let s = e_dot + psi * e;
    let d_hat = estimated_inertia(dy, m_hat);
    return -(gamma * dot(y, solve2(d_hat, s)));
}

// D^^ = D^ + m^ J_P^T J_P (kg m^2).
fn estimated_inertia(dy: Dynamics, m_hat: f32) -> mat2x2<f32> {
    return dy.d + (transpose(dy.jp) * dy.jp) * m_hat;
}

// The estimate m^ (kg) after one control period ts of payload_rate, projected onto
// [0, payload_max]: the plant mode's sampled update.
fn payload_update(kp: vec2<f32>, kd: vec2<f32>, gamma: f32, payload_max: f32, dy: Dynamics, m_hat: f32, y: vec2<f32>, e: vec2<f32>, e_dot: vec2<f32>, ts: f32) -> f32 {
    let rate = payload_rate(kp, kd, gamma, dy, m_hat, y, e, e_dot);
    return projected_estimate(payload_max, m_hat + rate * ts);
}

// The estimate held in [0, payload_max]: what the exact mode's state z.x means.
fn projected_estimate(payload_max: f32, m_hat: f32) -> f32 {
    return min(max(m_hat, 0.0), payload_max);
}

// payload_rate with the continuous law's projection (the exact mode): no motion outward at a
// bound, where m_hat is already projected.
fn projected_rate(payload_max: f32, m_hat: f32, rate: f32) -> f32 {
    let outward = (m_hat <= 0.0 && rate < 0.0) || (m_hat >= payload_max && rate > 0.0);
    return select(rate, 0.0, outward);
}

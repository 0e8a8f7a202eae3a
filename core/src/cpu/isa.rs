//! Which vector instructions the CPU engine uses, chosen when it runs, not when it is built.
//!
//! A release binary is built for the x86-64 baseline (SSE2) and runs on any x86-64 CPU; the
//! step kernels are compiled three more times inside functions marked
//! `#[target_feature(enable = ...)]`, one per instruction set, and [`Isa::best`] picks the
//! widest one the CPU has (`is_x86_feature_detected!`). Everything a kernel calls is
//! `#[inline(always)]`, so it is all compiled with the kernel's instructions (a function that
//! is not inlined would be compiled for the baseline). On aarch64 NEON is part of the baseline
//! and the kernels need no dispatch.
//!
//! `SYNCSWEEP_SIMD=scalar|sse2|avx2|avx512|neon` forces a choice (for tests and
//! measurements); asking for one the CPU lacks is an error.

use std::fmt;

/// Why an instruction set cannot be used: a name that is none, or one this CPU lacks; the
/// message names the choices.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum IsaError {
    /// `SYNCSWEEP_SIMD` (or `--engines cpu:ISA`) names no instruction set.
    #[error("SYNCSWEEP_SIMD={name}: unknown; expected one of {}", .choices.join(", "))]
    Unknown {
        /// The name given.
        name: String,
        /// The instruction sets there are.
        choices: Vec<&'static str>,
    },
    /// This CPU cannot run the instruction set named.
    #[error("SYNCSWEEP_SIMD={name}: this CPU cannot run it; it can run {}", .available.join(", "))]
    Unavailable {
        /// The name given.
        name: String,
        /// What this CPU can run.
        available: Vec<&'static str>,
    },
}

type Result<T> = std::result::Result<T, IsaError>;

/// An instruction set the CPU engine can run its kernels with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Isa {
    /// One network at a time, `f64` (the reference).
    Scalar,
    /// SSE2, 2 networks per vector (`F64x2`); every x86-64 CPU has it.
    Sse2,
    /// AVX2, 4 networks per vector (`F64x4`).
    Avx2,
    /// AVX-512, 8 networks per vector (`F64x8`).
    Avx512,
    /// NEON (aarch64), 2 networks per vector (`F64x2`).
    Neon,
}

impl Isa {
    /// Every instruction set, narrowest first.
    pub const ALL: [Isa; 5] = [Isa::Scalar, Isa::Sse2, Isa::Neon, Isa::Avx2, Isa::Avx512];

    /// Networks per vector.
    pub fn lanes(self) -> usize {
        match self {
            Isa::Scalar => 1,
            Isa::Sse2 | Isa::Neon => 2,
            Isa::Avx2 => 4,
            Isa::Avx512 => 8,
        }
    }

    /// The name used by `SYNCSWEEP_SIMD` and in outputs.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Scalar => "scalar",
            Isa::Sse2 => "sse2",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
            Isa::Neon => "neon",
        }
    }

    /// Parses a name.
    pub fn parse(s: &str) -> Option<Isa> {
        Isa::ALL.into_iter().find(|i| i.name() == s)
    }

    /// Whether this CPU can run it.
    pub fn is_available(self) -> bool {
        match self {
            Isa::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Sse2 => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => {
                is_x86_feature_detected!("avx2")
                    && is_x86_feature_detected!("fma")
                    && is_x86_feature_detected!("bmi1")
                    && is_x86_feature_detected!("bmi2")
                    && is_x86_feature_detected!("lzcnt")
                    && is_x86_feature_detected!("popcnt")
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => {
                Isa::Avx2.is_available()
                    && is_x86_feature_detected!("avx512f")
                    && is_x86_feature_detected!("avx512dq")
                    && is_x86_feature_detected!("avx512bw")
                    && is_x86_feature_detected!("avx512vl")
            }
            #[cfg(target_arch = "aarch64")]
            Isa::Neon => true,
            #[allow(unreachable_patterns)]
            _ => false,
        }
    }

    /// The instruction sets this CPU can run, narrowest first.
    pub fn available() -> Vec<Isa> {
        Isa::ALL.into_iter().filter(|i| i.is_available()).collect()
    }

    /// The widest available one, or `SYNCSWEEP_SIMD`'s choice.
    pub fn best() -> Result<Isa> {
        match std::env::var("SYNCSWEEP_SIMD") {
            Ok(name) if !name.is_empty() => Isa::from_name(&name),
            _ => Ok(Isa::widest()),
        }
    }

    /// The widest instruction set this CPU has.
    pub fn widest() -> Isa {
        *Isa::available().last().expect("scalar is always available")
    }

    /// The instruction set called `name`, if this CPU has it.
    pub fn from_name(name: &str) -> Result<Isa> {
        let isa = Isa::parse(name).ok_or_else(|| IsaError::Unknown {
            name: name.to_string(),
            choices: Isa::ALL.map(|i| i.name()).to_vec(),
        })?;
        if !isa.is_available() {
            return Err(IsaError::Unavailable {
                name: name.to_string(),
                available: Isa::available().iter().map(|i| i.name()).collect(),
            });
        }
        Ok(isa)
    }
}

impl fmt::Display for Isa {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} x{}", self.name(), self.lanes())
    }
}

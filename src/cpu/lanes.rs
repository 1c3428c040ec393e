//! Values of LANES groups side by side, so that the compiler turns each
//! model operation into vector instructions: 16 f32 lanes fill one AVX-512
//! register, or two AVX2 ones. The CPU path runs LANES groups in lockstep;
//! each lane is one group.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

use crate::error::{Error, Result};

/// 16, not 8, on AVX2 as well: with the whole step in the lanes, 16 lanes
/// ran 15 % faster than 8 there (docs/PERFORMANCE.md, "The CPU path's
/// lanes").
pub const LANES: usize = 16;

/// The vector instructions the CPU path runs on, the widest last. Every
/// level gives the same bits: no FMA is enabled, and every lane operation
/// is IEEE-rounded the same way at any width.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Simd {
    Portable,
    Avx2,
    /// AVX-512 F, VL, BW and DQ (Skylake-SP and later).
    Avx512,
}

impl Simd {
    pub const ALL: [Simd; 3] = [Simd::Portable, Simd::Avx2, Simd::Avx512];

    /// The widest this CPU has.
    pub fn detected() -> Simd {
        #[cfg(target_arch = "x86_64")]
        {
            use std::is_x86_feature_detected as has;
            if has!("avx2")
                && has!("avx512f")
                && has!("avx512vl")
                && has!("avx512bw")
                && has!("avx512dq")
            {
                return Simd::Avx512;
            }
            if has!("avx2") {
                return Simd::Avx2;
            }
        }
        Simd::Portable
    }

    pub fn name(self) -> &'static str {
        match self {
            Simd::Portable => "portable",
            Simd::Avx2 => "avx2",
            Simd::Avx512 => "avx512",
        }
    }

    /// The level to run: the widest the CPU has, or a narrower one named
    /// by `GPU_ALIGN_SIMD` (portable, avx2, avx512) to compare them. One
    /// wider than the CPU has is an error.
    pub fn from_env() -> Result<Simd> {
        let detected = Simd::detected();
        let Some(asked) = std::env::var_os("GPU_ALIGN_SIMD") else {
            return Ok(detected);
        };
        let asked = asked.to_string_lossy();
        let error = |message: String| Error::Config {
            key: "GPU_ALIGN_SIMD".into(),
            message,
        };
        let simd = Simd::ALL
            .into_iter()
            .find(|s| s.name() == asked)
            .ok_or_else(|| error(format!("'{asked}' is none of portable, avx2, avx512")))?;
        if simd > detected {
            return Err(error(format!(
                "this CPU has {} at most, not {}",
                detected.name(),
                simd.name()
            )));
        }
        Ok(simd)
    }
}

/// Defines `$name(simd, …)`, which runs `$inline` (an `#[inline(always)]`
/// function of the other arguments) compiled for `simd`, or for the widest
/// level this CPU has if `simd` is wider. With const parameters
/// (`fn name<const A: bool, …> = inline(…)`) each instance is compiled as
/// a function of its own, and `$inline` gets them in the same order.
macro_rules! with_simd {
    ($(#[$doc:meta])* $vis:vis fn $name:ident $(<$(const $c:ident: $ct:ty),+>)? = $inline:ident($($arg:ident: $ty:ty),*) $(-> $ret:ty)?) => {
        $(#[$doc])*
        $vis fn $name $(<$(const $c: $ct),+>)? (simd: $crate::cpu::lanes::Simd, $($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                use $crate::cpu::lanes::Simd;
                #[target_feature(enable = "avx2,avx512f,avx512vl,avx512bw,avx512dq")]
                unsafe fn avx512 $(<$(const $c: $ct),+>)? ($($arg: $ty),*) $(-> $ret)? {
                    $inline $(::<$($c),+>)? ($($arg),*)
                }
                #[target_feature(enable = "avx2")]
                unsafe fn avx2 $(<$(const $c: $ct),+>)? ($($arg: $ty),*) $(-> $ret)? {
                    $inline $(::<$($c),+>)? ($($arg),*)
                }
                match simd.min(Simd::detected()) {
                    // SAFETY: the CPU has these features, checked just above.
                    Simd::Avx512 => return unsafe { avx512 $(::<$($c),+>)? ($($arg),*) },
                    Simd::Avx2 => return unsafe { avx2 $(::<$($c),+>)? ($($arg),*) },
                    Simd::Portable => {}
                }
            }
            $inline $(::<$($c),+>)? ($($arg),*)
        }
    };
}
pub(crate) use with_simd;

/// `std::array::from_fn` in a form that is always inlined. The standard one
/// may be left out of line, and an out-of-line copy is compiled without the
/// caller's vector features: a third of the time went there before.
#[inline(always)]
pub fn each<T: Copy + Default, const N: usize>(f: impl Fn(usize) -> T) -> [T; N] {
    let mut out = [T::default(); N];
    for (i, o) in out.iter_mut().enumerate() {
        *o = f(i);
    }
    out
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct F32s(pub [f32; LANES]);

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct U32s(pub [u32; LANES]);

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Mask(pub [bool; LANES]);

impl F32s {
    #[inline(always)]
    pub fn splat(x: f32) -> Self {
        F32s([x; LANES])
    }
    #[inline(always)]
    pub fn map(self, f: impl Fn(f32) -> f32) -> Self {
        F32s(each(|l| f(self.0[l])))
    }
    #[inline(always)]
    pub fn zip(self, other: Self, f: impl Fn(f32, f32) -> f32) -> Self {
        F32s(each(|l| f(self.0[l], other.0[l])))
    }
    #[inline(always)]
    fn test(self, other: Self, f: impl Fn(f32, f32) -> bool) -> Mask {
        Mask(each(|l| f(self.0[l], other.0[l])))
    }
    #[inline(always)]
    pub fn lt(self, other: Self) -> Mask {
        self.test(other, |a, b| a < b)
    }
    #[inline(always)]
    pub fn le(self, other: Self) -> Mask {
        self.test(other, |a, b| a <= b)
    }
    #[inline(always)]
    pub fn ge(self, other: Self) -> Mask {
        self.test(other, |a, b| a >= b)
    }
    #[inline(always)]
    pub fn gt(self, other: Self) -> Mask {
        self.test(other, |a, b| a > b)
    }
}

impl U32s {
    #[inline(always)]
    pub fn splat(x: u32) -> Self {
        U32s([x; LANES])
    }
    #[inline(always)]
    pub fn map(self, f: impl Fn(u32) -> u32) -> Self {
        U32s(each(|l| f(self.0[l])))
    }
    #[inline(always)]
    pub fn map_f32(self, f: impl Fn(u32) -> f32) -> F32s {
        F32s(each(|l| f(self.0[l])))
    }
    /// Whether bit `i` is set, lane by lane.
    #[inline(always)]
    pub fn bit(self, i: u32) -> Mask {
        Mask(each(|l| (self.0[l] >> i) & 1 != 0))
    }
    #[inline(always)]
    pub fn eq(self, other: Self) -> Mask {
        Mask(each(|l| self.0[l] == other.0[l]))
    }
}

impl Mask {
    #[inline(always)]
    pub fn splat(b: bool) -> Self {
        Mask([b; LANES])
    }
    /// (A fold, not `Iterator::any`: without the early exit it is one
    /// vector test, `ktestw` or `vpmovmskb`, where a loop tests a mask.)
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().fold(false, |a, &b| a | b)
    }
    #[inline(always)]
    pub fn all(self) -> bool {
        self.0.iter().fold(true, |a, &b| a & b)
    }
    #[inline(always)]
    pub fn select(self, yes: F32s, no: F32s) -> F32s {
        F32s(each(|l| if self.0[l] { yes.0[l] } else { no.0[l] }))
    }
    #[inline(always)]
    pub fn select_u32(self, yes: U32s, no: U32s) -> U32s {
        U32s(each(|l| if self.0[l] { yes.0[l] } else { no.0[l] }))
    }
    /// 1 where set, 0 elsewhere.
    #[inline(always)]
    pub fn to_u32(self) -> U32s {
        U32s(each(|l| u32::from(self.0[l])))
    }
}

macro_rules! lanewise {
    ($ty:ident, $elem:ty, $($trait:ident $method:ident $op:tt),*) => {$(
        impl $trait for $ty {
            type Output = $ty;
            #[inline(always)]
            fn $method(self, rhs: $ty) -> $ty {
                $ty(each(|l| self.0[l] $op rhs.0[l]))
            }
        }
        impl $trait<$elem> for $ty {
            type Output = $ty;
            #[inline(always)]
            fn $method(self, rhs: $elem) -> $ty {
                $ty(each(|l| self.0[l] $op rhs))
            }
        }
    )*};
}

lanewise!(F32s, f32, Add add +, Sub sub -, Mul mul *, Div div /);
lanewise!(U32s, u32, BitOr bitor |, BitAnd bitand &);

impl BitAnd for Mask {
    type Output = Mask;
    #[inline(always)]
    fn bitand(self, rhs: Mask) -> Mask {
        Mask(each(|l| self.0[l] & rhs.0[l]))
    }
}

impl BitOr for Mask {
    type Output = Mask;
    #[inline(always)]
    fn bitor(self, rhs: Mask) -> Mask {
        Mask(each(|l| self.0[l] | rhs.0[l]))
    }
}

impl Not for Mask {
    type Output = Mask;
    #[inline(always)]
    fn not(self) -> Mask {
        Mask(each(|l| !self.0[l]))
    }
}

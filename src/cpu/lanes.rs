//! Values of LANES groups side by side, so that the compiler turns each
//! model operation into one vector instruction (8 f32 lanes fill AVX2).
//! The CPU path runs LANES groups in lockstep; each lane is one group.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

pub const LANES: usize = 8;

/// Defines `$name`, which runs `$inline` (an `#[inline(always)]` function
/// of the same arguments) compiled for AVX2 where the CPU has it, else as
/// built. No FMA is enabled, so both give the same bits.
macro_rules! with_avx2 {
    ($(#[$doc:meta])* $vis:vis fn $name:ident = $inline:ident($($arg:ident: $ty:ty),*) $(-> $ret:ty)?) => {
        $(#[$doc])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            if std::is_x86_feature_detected!("avx2") {
                #[target_feature(enable = "avx2")]
                unsafe fn avx2($($arg: $ty),*) $(-> $ret)? {
                    $inline($($arg),*)
                }
                // SAFETY: the CPU has AVX2, checked just above.
                return unsafe { avx2($($arg),*) };
            }
            $inline($($arg),*)
        }
    };
}
pub(crate) use with_avx2;

/// `std::array::from_fn` in a form that is always inlined. The standard one
/// may be left out of line, and an out-of-line copy is compiled without the
/// caller's AVX2: a third of the time went there before.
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
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().any(|&b| b)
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

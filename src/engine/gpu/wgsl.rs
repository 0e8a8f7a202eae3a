//! How a Rust struct describes its WGSL twin: [`WgslType`] (a field's WGSL spelling),
//! [`WgslStruct`] and its [`Member`]s (names, types, byte offsets, doc comments), written by the
//! [`gpu_struct!`] macro that declares the struct. The layouts (`layout`) are declared with it
//! and the prelude (`prelude`) writes their WGSL from it: the prelude depends on the layouts,
//! not the reverse.

/// A Rust type with a WGSL spelling of the same size and layout.
pub(crate) trait WgslType {
    /// The WGSL type name.
    fn wgsl() -> String;
}

impl WgslType for f32 {
    fn wgsl() -> String {
        "f32".into()
    }
}

impl WgslType for u32 {
    fn wgsl() -> String {
        "u32".into()
    }
}

/// `[f32; 2]` is a `vec2<f32>` (a joint pair, a point, a force): WGSL aligns it to 8 bytes, so
/// a struct places it at an even word (the reflection test holds every struct to that).
/// Longer arrays are `array<f32, N>` (4-byte aligned, stride 4).
impl<const N: usize> WgslType for [f32; N] {
    fn wgsl() -> String {
        if N == 2 {
            "vec2<f32>".into()
        } else {
            format!("array<f32, {N}>")
        }
    }
}

/// One field of a [`WgslStruct`].
#[derive(Clone, Debug)]
pub(crate) struct Member {
    /// Field name, the same on both sides.
    pub name: &'static str,
    /// WGSL type.
    pub wgsl: String,
    /// Byte offset in the Rust struct (`offset_of!`).
    pub offset: usize,
    /// Bytes.
    pub size: usize,
    /// The Rust doc comment, one entry per line; it becomes the WGSL comment.
    pub doc: &'static [&'static str],
}

/// A `#[repr(C)]` struct with a WGSL twin of the same name less its `Gpu` prefix.
pub(crate) trait WgslStruct: bytemuck::Pod {
    /// The WGSL name.
    const NAME: &'static str;
    /// The Rust doc comment, one entry per line.
    const DOC: &'static [&'static str];
    /// The fields in order.
    fn members() -> Vec<Member>;
}

/// Declares a `#[repr(C)]` Pod struct whose WGSL twin the prelude writes: `pub struct
/// GpuX => X { /// doc \n pub field: type, ... }`. Field types must implement [`WgslType`].
macro_rules! gpu_struct {
    (
        $(#[doc = $doc:literal])*
        pub struct $rust:ident => $wgsl:ident {
            $( $(#[doc = $fdoc:literal])* pub $f:ident : $t:ty ),* $(,)?
        }
    ) => {
        $(#[doc = $doc])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $rust {
            $( $(#[doc = $fdoc])* pub $f: $t ),*
        }

        impl $crate::engine::gpu::wgsl::WgslStruct for $rust {
            const NAME: &'static str = stringify!($wgsl);
            const DOC: &'static [&'static str] = &[$($doc),*];
            fn members() -> Vec<$crate::engine::gpu::wgsl::Member> {
                vec![$($crate::engine::gpu::wgsl::Member {
                    name: stringify!($f),
                    wgsl: <$t as $crate::engine::gpu::wgsl::WgslType>::wgsl(),
                    offset: std::mem::offset_of!($rust, $f),
                    size: std::mem::size_of::<$t>(),
                    doc: &[$($fdoc),*],
                }),*]
            }
        }

        impl $crate::engine::gpu::wgsl::WgslType for $rust {
            fn wgsl() -> String {
                stringify!($wgsl).into()
            }
        }
    };
}
pub(crate) use gpu_struct;

/// A struct's WGSL text and its description, for writing and for the reflection test.
pub struct StructDef {
    /// WGSL name.
    pub name: &'static str,
    /// Rust `size_of`.
    pub size: usize,
    /// Doc lines.
    pub doc: &'static [&'static str],
    /// Fields.
    pub members: Vec<Member>,
}

impl StructDef {
    /// The description of `T`.
    pub fn of<T: WgslStruct>() -> StructDef {
        StructDef {
            name: T::NAME,
            size: std::mem::size_of::<T>(),
            doc: T::DOC,
            members: T::members(),
        }
    }
}

//! Concepts with a fixed set of named values: lattices, filters, gradient methods, modes,
//! projections, storage layouts, signals, shading models.
//!
//! Each such enum implements [`Named`] once — its values, their names, aliases and one-line help
//! — and [`named!`](crate::named!) derives everything that reads names from that one table:
//! `Display`, `FromStr`, serde `Serialize`/`Deserialize` (scene files, JSON output) and clap's
//! `ValueEnum` (command-line values, their help and the `[possible values: …]` list). So a value
//! is spelt once, parsed by one parser everywhere, and a new value shows up in the CLI help, the
//! scene parser and every error message without another edit.

/// A concept whose values are named.
pub trait Named: Copy + PartialEq + Sized + 'static {
    /// What one value is called in messages ("filter", "mode").
    const WHAT: &'static str;
    /// Every value, in the order help and error messages list them.
    fn all() -> &'static [Self];
    /// The name on the command line, in scene files and in JSON.
    fn name(self) -> &'static str;
    /// Further names accepted when parsing (never printed).
    fn aliases(self) -> &'static [&'static str] {
        &[]
    }
    /// One line for the CLI help.
    fn help(self) -> &'static str {
        ""
    }
}

/// The value named `s` (or with `s` as an alias, in any case); otherwise an error that lists
/// the names.
pub fn parse<T: Named>(s: &str) -> Result<T, String> {
    let is = |n: &str| n.eq_ignore_ascii_case(s);
    T::all()
        .iter()
        .copied()
        .find(|v| is(v.name()) || v.aliases().iter().any(|a| is(a)))
        .ok_or_else(|| {
            format!(
                "unknown {} '{s}' (expected one of: {})",
                T::WHAT,
                names::<T>().join(", ")
            )
        })
}

/// Every name of `T`, in table order.
pub fn names<T: Named>() -> Vec<&'static str> {
    T::all().iter().map(|v| v.name()).collect()
}

/// Implements `Display`, `FromStr`, `Serialize`, `Deserialize` and `clap::ValueEnum` for a
/// [`Named`] type from its table.
#[macro_export]
macro_rules! named {
    ($t:ty) => {
        impl ::std::fmt::Display for $t {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str($crate::named::Named::name(*self))
            }
        }
        impl ::std::str::FromStr for $t {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                $crate::named::parse(s)
            }
        }
        impl ::serde::Serialize for $t {
            fn serialize<S: ::serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str($crate::named::Named::name(*self))
            }
        }
        impl<'de> ::serde::Deserialize<'de> for $t {
            fn deserialize<D: ::serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let s = <::std::borrow::Cow<'de, str> as ::serde::Deserialize>::deserialize(d)?;
                $crate::named::parse(&s).map_err(::serde::de::Error::custom)
            }
        }
        impl ::clap::ValueEnum for $t {
            fn value_variants<'a>() -> &'a [Self] {
                <$t as $crate::named::Named>::all()
            }
            fn to_possible_value(&self) -> Option<::clap::builder::PossibleValue> {
                let v = *self;
                let mut p = ::clap::builder::PossibleValue::new($crate::named::Named::name(v))
                    .aliases($crate::named::Named::aliases(v).iter().copied());
                let help = $crate::named::Named::help(v);
                if !help.is_empty() {
                    p = p.help(help);
                }
                Some(p)
            }
        }
    };
}

/// Declares a [`Named`] enum from its table: each value with its name, aliases and help. It
/// defines the enum, `ALL` (every value, in table order), an inherent `name()`, the [`Named`]
/// impl and, through [`named!`](crate::named!), every trait that reads names.
///
/// ```ignore
/// named_enum! {
///     /// How pixel rays are formed.
///     #[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
///     pub enum Projection("projection") {
///         #[default]
///         Perspective = "perspective" | "persp" => "rays from the eye",
///         Orthographic = "orthographic" | "ortho" => "parallel rays",
///     }
/// }
/// ```
#[macro_export]
macro_rules! named_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident ($what:literal) {
            $(
                $(#[$vmeta:meta])*
                $var:ident = $str:literal $(| $alias:literal)* => $help:literal
            ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis enum $name {
            $( $(#[$vmeta])* $var, )+
        }

        impl $name {
            /// Every value, in table order.
            pub const ALL: [$name; [$(stringify!($var)),+].len()] = [$($name::$var),+];

            /// The name on the command line, in scene files and in JSON.
            pub fn name(self) -> &'static str {
                $crate::named::Named::name(self)
            }
        }

        impl $crate::named::Named for $name {
            const WHAT: &'static str = $what;
            fn all() -> &'static [Self] {
                &Self::ALL
            }
            fn name(self) -> &'static str {
                match self {
                    $($name::$var => $str,)+
                }
            }
            fn aliases(self) -> &'static [&'static str] {
                match self {
                    $($name::$var => &[$($alias),*],)+
                }
            }
            fn help(self) -> &'static str {
                match self {
                    $($name::$var => $help,)+
                }
            }
        }
        $crate::named!($name);
    };
}

//! `str_enum!`: an enum whose values have one fixed spelling, the one
//! `trace.json`, the wire protocol and the files under `domains/` use. It
//! derives nothing by itself (the caller lists its derives); it adds a serde
//! rename per value, `ALL`, `as_str`, `parse`, `Display`, `FromStr`, and
//! comparison with `str`, so code and tests can still say
//! `source == "edge"` while the field is typed.

/// Declares a string-spelled enum: `Variant = "spelling",` per value.
#[macro_export]
macro_rules! str_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident {
            $( $(#[$vmeta:meta])* $variant:ident = $text:literal, )+
        }
    ) => {
        $(#[$meta])*
        $vis enum $name {
            $( $(#[$vmeta])* #[serde(rename = $text)] $variant, )+
        }

        impl $name {
            /// Every value, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The one spelling of the value.
            pub fn as_str(&self) -> &'static str {
                match self {
                    $( $name::$variant => $text, )+
                }
            }

            /// The value spelled exactly `s`, if any.
            pub fn parse(s: &str) -> ::std::option::Option<$name> {
                match s {
                    $( $text => ::std::option::Option::Some($name::$variant), )+
                    _ => ::std::option::Option::None,
                }
            }
        }

        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.as_str())
            }
        }

        impl ::std::str::FromStr for $name {
            type Err = $crate::UnknownName;
            fn from_str(s: &str) -> ::std::result::Result<$name, $crate::UnknownName> {
                $name::parse(s).ok_or_else(|| $crate::UnknownName {
                    kind: stringify!($name),
                    name: s.to_string(),
                })
            }
        }

        impl PartialEq<str> for $name {
            fn eq(&self, other: &str) -> bool {
                self.as_str() == other
            }
        }

        impl PartialEq<&str> for $name {
            fn eq(&self, other: &&str) -> bool {
                self.as_str() == *other
            }
        }
    };
}

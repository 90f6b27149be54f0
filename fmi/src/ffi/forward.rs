//! The forwarding rows of both symbol tables (`export2.rs`, `export3.rs`).

/// The entry points of a symbol table (`export2.rs`, `export3.rs`) that pass their arguments
/// on to a function of `crate::ffi::<module>` instantiated for the model: one row
/// `fmiXName(the arguments after the instance) => module::function(what it is passed after the
/// instance);` a function, whose instance argument has the C type `$c` and whose result the C
/// type `$status`. Used by [`crate::export_fmu!`] only.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi_forward {
    ($model:ty, $id:ident, $c:ty => $status:ty; $($name:ident($($arg:ident: $t:ty),* $(,)?) => $m:ident::$f:ident($($pass:expr),* $(,)?);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: $c, $($arg: $t),*) -> $status {
            $crate::ffi::$m::$f::<$model, $id>(c, $($pass),*)
        }
    )*};
}

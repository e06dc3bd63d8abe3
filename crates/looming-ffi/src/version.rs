//! The library's version, for C callers that check what they linked.

use core::ffi::c_char;

/// The crate version, NUL-terminated.
const VERSION: &core::ffi::CStr =
    match core::ffi::CStr::from_bytes_with_nul(concat!(env!("CARGO_PKG_VERSION"), "\0").as_bytes())
    {
        Ok(version) => version,
        Err(_) => c"unknown",
    };

/// The library version (`"MAJOR.MINOR.PATCH"`), a static NUL-terminated
/// string (never NULL, never to be freed).
#[unsafe(no_mangle)]
pub extern "C" fn looming_version() -> *const c_char {
    VERSION.as_ptr()
}

#[cfg(test)]
mod tests {
    #[test]
    fn version_is_the_crate_version() {
        // SAFETY: the returned pointer is a static NUL-terminated string.
        let version = unsafe { core::ffi::CStr::from_ptr(super::looming_version()) };
        assert_eq!(version.to_str(), Ok(env!("CARGO_PKG_VERSION")));
    }
}

//! Builds the OMPL shim of the side-by-side benchmark when the `ompl` feature is on; does
//! nothing otherwise (the default build needs no C++ compiler and no OMPL).

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    #[cfg(feature = "ompl")]
    ompl();
}

/// Compiles `ompl/shim.cpp` against the system's OMPL 1.5 (`/usr/include/ompl-1.5`, or the
/// folder in `OMPL_INCLUDE_DIR`) and links `libompl`.
#[cfg(feature = "ompl")]
fn ompl() {
    println!("cargo:rerun-if-changed=ompl/shim.cpp");
    println!("cargo:rerun-if-env-changed=OMPL_INCLUDE_DIR");
    let include =
        std::env::var("OMPL_INCLUDE_DIR").unwrap_or_else(|_| "/usr/include/ompl-1.5".to_string());
    cc::Build::new()
        .cpp(true)
        .std("c++17")
        .file("ompl/shim.cpp")
        .include(&include)
        .include("/usr/include/eigen3")
        .opt_level(3)
        .flag_if_supported("-march=native")
        .warnings(false)
        .compile("c2g_ompl_shim");
    println!("cargo:rustc-link-lib=dylib=ompl");
}

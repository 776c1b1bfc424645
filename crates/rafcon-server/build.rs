//! Rebuilds the server when the GUI build (`gui/dist`) changes, so that the embedded copy is current.

fn main() {
    println!("cargo:rerun-if-changed=../../gui/dist");
    println!("cargo:rerun-if-changed=../../gui/dist/index.html");
    println!("cargo:rerun-if-changed=../../gui/dist/assets");
}

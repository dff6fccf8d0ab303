//! Writes `target/fmu/Tether.fmu` from the release library, and refreshes the checked-in
//! `modelDescription/modelDescription.xml`. Run through `build/package`, which builds the
//! release library first.

use std::io::Write;
use std::path::{Path, PathBuf};

use zip::write::SimpleFileOptions;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let xml = tether::model_description::model_description();
    std::fs::write(root.join("modelDescription/modelDescription.xml"), &xml)?;
    let target =
        std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from);
    let library = target.join("release/libtether.so");
    let binary = std::fs::read(&library).map_err(|e| {
        format!(
            "{}: {e} (build with `cargo build --release` first)",
            library.display()
        )
    })?;
    let template = std::fs::read_to_string(root.join("modelDescription/documentation/index.html"))?;
    let documentation = template
        .replace("<!-- VARIABLES -->", &variable_table())
        .into_bytes();
    let out_dir = target.join("fmu");
    std::fs::create_dir_all(&out_dir)?;
    let fmu = out_dir.join("Tether.fmu");
    write_fmu(&fmu, &xml, &binary, &documentation)?;
    println!("wrote {}", fmu.display());
    Ok(())
}

/// The interface as an HTML table, from the variable table.
fn variable_table() -> String {
    use tether::variables::{VARIABLES, start_value};
    let mut html = String::from(
        "<table>\n<tr><th>name</th><th>causality</th><th>variability</th><th>unit</th><th>start</th><th>meaning</th></tr>\n",
    );
    for v in VARIABLES {
        html += &format!(
            "<tr><td><code>{}</code></td><td>{:?}</td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            v.name,
            v.causality,
            v.variability,
            v.unit.unwrap_or(""),
            start_value(v.vr).unwrap_or_default(),
            v.description.replace('<', "&lt;").replace('>', "&gt;")
        );
    }
    html + "</table>"
}

fn write_fmu(
    path: &Path,
    xml: &str,
    binary: &[u8],
    documentation: &[u8],
) -> Result<(), Box<dyn std::error::Error>> {
    let mut zip = zip::ZipWriter::new(std::fs::File::create(path)?);
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("modelDescription.xml", options)?;
    zip.write_all(xml.as_bytes())?;
    zip.start_file(
        "binaries/linux64/tether.so",
        options.unix_permissions(0o755),
    )?;
    zip.write_all(binary)?;
    zip.start_file("documentation/index.html", options)?;
    zip.write_all(documentation)?;
    zip.finish()?;
    Ok(())
}

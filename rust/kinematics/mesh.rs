//! Mesh collision geometry of a URDF link: the file a `<mesh filename=...>`
//! names, found the way ROS tools find it, and read by mesh-loader (STL, OBJ,
//! COLLADA). The collision tests use the mesh's convex hull, as pybullet does
//! for moving links.

use std::cell::Cell;
use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::Once;

use nalgebra::Point3;

use crate::error::Error;

/// The largest mesh file read, bytes: far above any robot's collision mesh
/// (pybullet_data's and example-robot-data's are below 10 MiB), and a bound
/// on what a file can make the loader allocate.
pub const MAX_MESH_BYTES: u64 = 256 << 20;

/// The file a URDF mesh name points to: `package://NAME/rest` is `rest`
/// under a folder `NAME` inside one of `package_dirs` (or `package_dirs`
/// entries named `NAME` themselves); `file://` and plain names are absolute
/// or relative to `base_dir`, the URDF's folder.
pub(crate) fn resolve(
    filename: &str,
    base_dir: Option<&Path>,
    package_dirs: &[PathBuf],
) -> Result<PathBuf, Error> {
    let relative_to_base = |rest: &str| match base_dir {
        Some(dir) if !Path::new(rest).is_absolute() => dir.join(rest),
        _ => PathBuf::from(rest),
    };
    if let Some(rest) = filename.strip_prefix("package://") {
        let (package, inside) = rest.split_once('/').unwrap_or((rest, ""));
        let mut tried = Vec::new();
        for dir in package_dirs
            .iter()
            .chain(base_dir.map(Path::to_path_buf).iter())
        {
            for root in [dir.join(package), dir.clone()] {
                let candidate = if root.ends_with(package) {
                    root.join(inside)
                } else {
                    continue;
                };
                if candidate.is_file() {
                    return Ok(candidate);
                }
                tried.push(candidate);
            }
        }
        return Err(Error::Urdf(format!(
            "mesh {filename:?}: package {package:?} not found (looked for {}); pass the folder that holds it in package_dirs",
            if tried.is_empty() {
                "nothing: no package_dirs given".to_string()
            } else {
                tried.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
            }
        )));
    }
    let path = relative_to_base(filename.strip_prefix("file://").unwrap_or(filename));
    if path.is_file() {
        Ok(path)
    } else if path.exists() {
        Err(Error::Urdf(format!(
            "mesh {} (from {filename:?}) is not a regular file",
            path.display()
        )))
    } else {
        Err(Error::Urdf(format!(
            "mesh file {} (from {filename:?}) does not exist",
            path.display()
        )))
    }
}

/// The vertices of the mesh file at `path`, scaled by `scale`, in the mesh's
/// frame. An unreadable, unknown, malformed or empty file is an error naming
/// it; no file can make the loader panic through to the caller or allocate
/// beyond what its size bounds.
pub(crate) fn vertices(path: &Path, scale: [f64; 3]) -> Result<Vec<Point3<f64>>, Error> {
    let bytes = read_bounded(path)?;
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("dae"))
    {
        check_collada_counts(&bytes, path)?;
    }
    let loaded = quietly(|| {
        mesh_loader::Loader::default()
            .merge_meshes(true)
            .load_from_slice(&bytes, path)
    });
    let scene = match loaded {
        Ok(Ok(scene)) => scene,
        Ok(Err(e)) => {
            // mesh-loader 0.1.13 writes a few messages with a literal `{path:?}`
            let e = e
                .to_string()
                .replace(" {path:?}", "")
                .replace(" ({path:?})", "");
            return Err(Error::Urdf(format!(
                "cannot read mesh {}: {e}",
                path.display()
            )));
        }
        Err(why) => {
            return Err(Error::Urdf(format!(
                "cannot read mesh {}: the file is malformed ({why})",
                path.display()
            )))
        }
    };
    let points: Vec<Point3<f64>> = scene
        .meshes
        .iter()
        .flat_map(|m| m.vertices.iter())
        .map(|v| {
            Point3::new(
                f64::from(v[0]) * scale[0],
                f64::from(v[1]) * scale[1],
                f64::from(v[2]) * scale[2],
            )
        })
        .collect();
    // A triangle soup (STL) repeats each corner about six times: the hull of
    // the distinct points is the same hull, built from a sixth of them.
    let mut points = points;
    points.sort_unstable_by_key(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]);
    points.dedup();
    if points.len() < 4 {
        return Err(Error::Urdf(format!(
            "mesh {} has {} vertices; a collision hull needs at least 4",
            path.display(),
            points.len()
        )));
    }
    if let Some(p) = points.iter().find(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(Error::Urdf(format!(
            "mesh {} has a non-finite vertex {p:?}",
            path.display()
        )));
    }
    Ok(points)
}

/// The bytes of a regular file of at most [`MAX_MESH_BYTES`].
fn read_bounded(path: &Path) -> Result<Vec<u8>, Error> {
    let meta = std::fs::metadata(path)
        .map_err(|e| Error::Urdf(format!("cannot read mesh {}: {e}", path.display())))?;
    if !meta.is_file() {
        return Err(Error::Urdf(format!(
            "mesh {} is not a regular file",
            path.display()
        )));
    }
    if meta.len() > MAX_MESH_BYTES {
        return Err(Error::Urdf(format!(
            "mesh {} has {} bytes; at most {MAX_MESH_BYTES} are read",
            path.display(),
            meta.len()
        )));
    }
    std::fs::read(path)
        .map_err(|e| Error::Urdf(format!("cannot read mesh {}: {e}", path.display())))
}

/// The primitive elements of COLLADA whose index array mesh-loader sizes
/// before reading it, and how many indices each of `count` primitives has
/// (a polylist's are its `vcount` values).
const SIZED_PRIMITIVES: [(&str, u64); 3] = [("triangles", 3), ("lines", 2), ("polylist", 0)];

/// COLLADA declares sizes before its data (`count`, `stride`, `offset`,
/// `vcount`), and mesh-loader reserves memory by them. Every declared item
/// is written out in the document, each number taking at least two bytes
/// (a digit and a separator), so a document of `n` bytes declaring more
/// than `n / 2` of anything is malformed: refused here, before the loader
/// would try to allocate it (a 700-byte file once asked for 48 GB).
fn check_collada_counts(bytes: &[u8], path: &Path) -> Result<(), Error> {
    let fail = |what: String| {
        Err(Error::Urdf(format!(
            "cannot read mesh {}: {what}",
            path.display()
        )))
    };
    let Ok(text) = std::str::from_utf8(bytes) else {
        return fail("a COLLADA file must be UTF-8 text".into());
    };
    let options = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = match roxmltree::Document::parse_with_options(text, options) {
        Ok(doc) => doc,
        Err(e) => return fail(format!("not well-formed XML ({e})")),
    };
    let limit = bytes.len() as u64 / 2;
    let number = |node: roxmltree::Node, name: &str| -> Result<Option<u64>, Error> {
        match node.attribute(name) {
            None => Ok(None),
            Some(v) => match v.trim().parse::<u64>() {
                Ok(n) if n <= limit => Ok(Some(n)),
                _ => Err(Error::Urdf(format!(
                    "cannot read mesh {}: {name}=\"{v}\" on <{}> is not a whole number up to {limit}, half the file's size",
                    path.display(),
                    node.tag_name().name()
                ))),
            },
        }
    };
    for node in doc.descendants().filter(roxmltree::Node::is_element) {
        for name in ["count", "offset", "set"] {
            number(node, name)?;
        }
        if number(node, "stride")? == Some(0) {
            return fail(format!("stride=\"0\" on <{}>", node.tag_name().name()));
        }
        let tag = node.tag_name().name();
        let Some(&(_, per)) = SIZED_PRIMITIVES.iter().find(|(t, _)| *t == tag) else {
            continue;
        };
        let mut stride = 1u64;
        let mut indices = number(node, "count")?.unwrap_or(0).saturating_mul(per);
        for child in node.children().filter(roxmltree::Node::is_element) {
            match child.tag_name().name() {
                "input" => stride = stride.max(number(child, "offset")?.unwrap_or(0) + 1),
                "vcount" if per == 0 => {
                    indices = child
                        .text()
                        .unwrap_or("")
                        .split_ascii_whitespace()
                        .map(|v| v.parse::<u64>().unwrap_or(u64::MAX))
                        .fold(0u64, u64::saturating_add);
                }
                _ => {}
            }
        }
        if indices.saturating_mul(stride) > limit {
            return fail(format!(
                "<{tag}> declares {indices} vertices of {stride} indices each, more than the file can hold"
            ));
        }
    }
    Ok(())
}

thread_local! {
    /// Set while this thread runs the mesh loader: its panics are caught and
    /// reported as errors, so the panic hook stays silent for them.
    static IN_LOADER: Cell<bool> = const { Cell::new(false) };
}

/// Runs `f`, turning a panic inside it into `Err(message)`. The panic hook
/// is wrapped once so that it says nothing for panics caught here and
/// forwards every other panic to the hook that was installed before.
fn quietly<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if !IN_LOADER.with(Cell::get) {
                previous(info);
            }
        }));
    });
    IN_LOADER.with(|c| c.set(true));
    let out = panic::catch_unwind(AssertUnwindSafe(f));
    IN_LOADER.with(|c| c.set(false));
    out.map_err(|payload| {
        payload
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| payload.downcast_ref::<&str>().map(|s| (*s).to_string()))
            .unwrap_or_else(|| "the mesh loader failed".to_string())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tetrahedron in COLLADA, with `triangles` and the position accessor
    /// written as given.
    fn collada(triangles: &str, accessor: &str, indices: &str) -> String {
        format!(
            r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <library_geometries>
    <geometry id="g" name="g">
      <mesh>
        <source id="pos">
          <float_array id="pos-array" count="12">0 0 0 1 0 0 0 1 0 0 0 1</float_array>
          <technique_common>
            <accessor source="#pos-array" {accessor}>
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="v"><input semantic="POSITION" source="#pos"/></vertices>
        <triangles {triangles}><input semantic="VERTEX" source="#v" offset="0"/><p>{indices}</p></triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
"##
        )
    }

    fn load(text: &str) -> Result<Vec<Point3<f64>>, Error> {
        let dir = std::env::temp_dir().join(format!("reachrl-mesh-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!(
            "{:x}.dae",
            text.len() * 31 + text.bytes().map(usize::from).sum::<usize>()
        ));
        std::fs::write(&path, text).unwrap();
        let out = vertices(&path, [1.0; 3]);
        std::fs::remove_file(&path).unwrap();
        out
    }

    const GOOD: (&str, &str, &str) = (
        r#"count="4""#,
        r#"count="4" stride="3""#,
        "0 1 2 0 1 3 0 2 3 1 2 3",
    );

    #[test]
    fn a_well_formed_collada_file_loads() {
        let points = load(&collada(GOOD.0, GOOD.1, GOOD.2)).unwrap();
        assert!(points.len() >= 4);
    }

    #[test]
    fn malformed_collada_files_are_errors_not_panics_or_aborts() {
        for (triangles, accessor, indices, says) in [
            // an index past the 4 vertices: an index out of bounds inside the loader
            (GOOD.0, GOOD.1, "0 1 2 0 1 99 0 2 3 1 2 3", "malformed"),
            // 4e9 triangles declared in a small file: a 48 GB allocation
            (
                r#"count='4000000000'"#,
                GOOD.1,
                GOOD.2,
                "count=\"4000000000\"",
            ),
            // an accessor over more floats than its array has: an assertion in the loader
            (GOOD.0, r#"count="400" stride="3""#, GOOD.2, "malformed"),
            (GOOD.0, r#"count="4" stride="0""#, GOOD.2, "stride=\"0\""),
            (GOOD.0, r#"count="-4" stride="3""#, GOOD.2, "count=\"-4\""),
            // an input offset of 4e9: the loader reserves count x 3 x (offset + 1) indices
            (GOOD.0, GOOD.1, GOOD.2, "offset=\"4000000000\""),
        ] {
            let mut doc = collada(triangles, accessor, indices);
            if says.starts_with("offset") {
                doc = doc.replace(r#"offset="0""#, r#"offset="4000000000""#);
            }
            let err = load(&doc).unwrap_err().to_string();
            assert!(err.contains(says) && err.contains(".dae"), "{err}");
        }
    }

    /// Random mutants of the tetrahedron: numbers (counts, strides, indices,
    /// coordinates) replaced by hostile ones, spans deleted, elements
    /// duplicated. Each is read or refused; none panics past `vertices` or
    /// aborts. `REACHRL_FUZZ_CASES` sets the count (default 2000; run once
    /// with 100 000).
    #[test]
    fn collada_mutants_are_read_or_refused() {
        use rand::{RngExt, SeedableRng};
        let cases: usize = std::env::var("REACHRL_FUZZ_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(2000);
        let hostile = [
            "0",
            "-1",
            "99",
            "4000000000",
            "18446744073709551615",
            "1e9",
            "nan",
            "",
            "3 3",
            "x",
            "2147483648",
        ];
        let base = collada(GOOD.0, GOOD.1, GOOD.2);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (mut read, mut refused) = (0, 0);
        for case in 0..cases {
            let mut doc = base.clone();
            for _ in 0..rng.random_range(1..4) {
                let at = rng.random_range(0..doc.len());
                match rng.random_range(0..3) {
                    0 => {
                        // the number (or quoted value) after `at` becomes a hostile one
                        let digits: Vec<usize> = doc[at..]
                            .char_indices()
                            .filter(|(_, c)| c.is_ascii_digit())
                            .map(|(i, _)| i + at)
                            .take(1)
                            .collect();
                        if let Some(&i) = digits.first() {
                            let end = doc[i..]
                                .find(|c: char| !c.is_ascii_digit() && c != '.')
                                .map_or(doc.len(), |e| e + i);
                            doc.replace_range(i..end, hostile[rng.random_range(0..hostile.len())]);
                        }
                    }
                    1 => {
                        let end = (at + rng.random_range(1..30)).min(doc.len());
                        doc.replace_range(at..end, "");
                    }
                    _ => {
                        if let Some(open) = doc[at..].find('<').map(|o| o + at) {
                            if let Some(close) = doc[open..].find('>').map(|c| c + open + 1) {
                                let piece = doc[open..close].to_string();
                                doc.insert_str(close, &piece);
                            }
                        }
                    }
                }
            }
            let outcome = std::panic::catch_unwind(|| load(&doc));
            match outcome {
                Ok(Ok(_)) => read += 1,
                Ok(Err(_)) => refused += 1,
                Err(_) => panic!("mutant {case} panicked:\n{doc}"),
            }
        }
        eprintln!("{cases} COLLADA mutants: {read} read, {refused} refused");
        assert!(refused > 0);
    }

    #[test]
    fn an_unknown_mesh_format_is_named_with_its_file() {
        let dir = std::env::temp_dir().join(format!("reachrl-ply-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("part.ply");
        std::fs::write(&path, "ply\nformat ascii 1.0\nend_header\n").unwrap();
        let err = vertices(&path, [1.0; 3]).unwrap_err().to_string();
        std::fs::remove_file(&path).unwrap();
        assert!(err.contains("part.ply") && !err.contains("{path"), "{err}");
    }

    #[test]
    fn folders_and_devices_are_not_read_as_meshes() {
        let err = vertices(&std::env::temp_dir(), [1.0; 3])
            .unwrap_err()
            .to_string();
        assert!(err.contains("is not a regular file"), "{err}");
        if Path::new("/dev/zero").exists() {
            let err = vertices(Path::new("/dev/zero"), [1.0; 3])
                .unwrap_err()
                .to_string();
            assert!(err.contains("is not a regular file"), "{err}");
        }
    }
}

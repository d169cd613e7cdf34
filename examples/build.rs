//! The BVH build on its own (issue 9's build goal): times the tree
//! (`Bvh::build` over the scene's triangles) and the whole `flatten` (the
//! tree, then triangles, shading records and nodes in the device's layout)
//! several times, printing each and their medians, with the tree's node
//! count and SAH cost (a deterministic measure of its quality, to compare
//! a builder change by beside its time).
//!
//! ```sh
//! cargo run --release --example build -- scenes/dragon.toml 5
//! ```

use std::time::Instant;

use caustica::accel::bvh::{Aabb, Bvh, MAX_LEAF};

fn main() -> caustica::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| "scenes/dragon.toml".into());
    let repeat: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(5).max(1);
    let scene = caustica::scene::file::load(std::path::Path::new(&path))?;
    // Every world-space triangle's box, as flatten bounds them.
    let bounds: Vec<Aabb> = scene
        .meshes
        .iter()
        .flat_map(|m| {
            m.triangles
                .iter()
                .map(|t| Aabb::of_points(&t.map(|i| m.positions[i as usize])))
        })
        .collect();
    if bounds.is_empty() {
        eprintln!("{path}: no world-space triangles to build over");
        std::process::exit(1);
    }
    let (mut trees, mut flats) = (Vec::new(), Vec::new());
    for _ in 0..repeat {
        let start = Instant::now();
        let bvh = Bvh::build(&bounds, MAX_LEAF);
        let tree = start.elapsed().as_secs_f64();
        let start = Instant::now();
        let flat = caustica::flatten::flatten(&scene);
        let whole = start.elapsed().as_secs_f64();
        println!(
            "{path}: {} triangles, tree {:.1} ms ({} nodes, SAH cost {:.2}), flatten {:.1} ms",
            flat.triangles.len(),
            tree * 1e3,
            bvh.nodes.len(),
            bvh.sah_cost(),
            whole * 1e3
        );
        trees.push(tree);
        flats.push(whole);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2] * 1e3
    };
    println!(
        "median of {repeat}: tree {:.1} ms, flatten {:.1} ms",
        median(&mut trees),
        median(&mut flats)
    );
    Ok(())
}

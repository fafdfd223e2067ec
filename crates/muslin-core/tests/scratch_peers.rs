use muslin_core::*;
#[test]
fn peers_scene_quick() {
    let sphere = shapes::uv_sphere(0.5, 60, 41);
    let mut fabric = Fabric::default();
    fabric.thickness = 0.01;
    fabric.stretch_warp = std::env::var("K")
        .map(|s| s.parse().unwrap())
        .unwrap_or(20.0);
    fabric.stretch_weft = fabric.stretch_warp;
    fabric.shear = fabric.stretch_warp / 4.0;
    fabric.stretch_damping = std::env::var("D")
        .map(|s| s.parse().unwrap())
        .unwrap_or(0.002);
    fabric.friction = Friction::coulomb(0.5);
    let mut piece = Piece::new("sheet", Contour::rectangle(2.0, 2.0), 2.0 / 69.0);
    piece.placement = Placement::horizontal(DVec3::new(-1.0, 0.6, 1.0));
    let g: usize = std::env::var("G").map(|s| s.parse().unwrap()).unwrap_or(0);
    let grid = if g == 0 {
        GridSpec::Auto
    } else {
        GridSpec::Fixed([g, g, g])
    };
    let model = ModelBuilder::new(fabric)
        .piece(piece)
        .object("sphere", sphere)
        .grid(grid)
        .build()
        .unwrap();
    println!(
        "particles {} stable dt {}",
        model.particle_count(),
        model.stable_step_estimate()
    );
    let mut sim = Simulation::new(model, 1.0 / 600.0);
    let t = std::time::Instant::now();
    sim.run(1000, |_| {});
    println!("wall {:?}", t.elapsed());
    let r = sim.report();
    println!("{:#?}", r);
    let min_r = sim
        .state
        .positions
        .iter()
        .map(|p| p.length())
        .fold(f64::INFINITY, f64::min);
    println!("min r {min_r}");
}
#[test]
fn peers_distances() {
    let sphere = shapes::uv_sphere(0.5, 60, 41);
    let mut fabric = Fabric::default();
    fabric.thickness = 0.01;
    fabric.stretch_warp = 20.0;
    fabric.stretch_weft = 20.0;
    fabric.shear = 5.0;
    fabric.stretch_damping = 0.002;
    let mut piece = Piece::new("sheet", Contour::rectangle(2.0, 2.0), 2.0 / 69.0);
    piece.placement = Placement::horizontal(DVec3::new(-1.0, 0.6, 1.0));
    let model = ModelBuilder::new(fabric)
        .piece(piece)
        .object("sphere", sphere)
        .build()
        .unwrap();
    let mut sim = Simulation::new(model, 1.0 / 600.0);
    for k in 0..10 {
        sim.run(100, |_| {});
        let obj = &sim.model.objects[0];
        let mut hist = [0usize; 6];
        let mut minr = f64::INFINITY;
        let mut mind = f64::INFINITY;
        for (i, p) in sim.state.positions.iter().enumerate() {
            if let Some(d) = obj.distance_within(*p, 0.05) {
                mind = mind.min(d);
                let b = ((d / 0.01) * 5.0) as usize;
                hist[b.min(5)] += 1;
                if d < 0.008 && k == 9 {
                    println!(
                        "p{i} d {d:.5} r {:.5} contact {:?} last {:?}",
                        p.length(),
                        sim.state.contacts[i].is_some(),
                        sim.state.last_contacts[i].is_some()
                    );
                }
            }
            minr = minr.min(p.length());
        }
        println!(
            "step {} minr {minr:.5} mind {mind:.5} hist(0..1cm by 2mm) {:?}",
            sim.state.step, hist
        );
    }
}

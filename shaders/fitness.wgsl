// SPEC §7: the fitness term of one step for the group whose headings start
// at headings[base]. Twin: src/cpu/fitness.rs.

var<workgroup> headings: array<f32, WORKGROUP>;

fn angular_distance(a: f32, b: f32) -> f32 {
    let d = abs(a - b);
    return select(d, TAU - d, d > PI);
}

// 1 − H_t/π: rows r in ascending order, each over c > r ascending.
fn alignment_term(base: u32) -> f32 {
    let n = params.robots;
    var spread = 0.0;
    for (var r = 0u; r < n; r++) {
        var row = 0.0;
        for (var c = r + 1u; c < n; c++) {
            let d = angular_distance(headings[base + r], headings[base + c]);
            row = select(row + d, max(row, d), params.fitness_pairs == PAIRS_MAX);
        }
        spread = select(spread + row, max(spread, row), params.fitness_pairs == PAIRS_MAX);
    }
    if (params.fitness_pairs != PAIRS_MAX) {
        spread = spread / f32(n * (n - 1u) / 2u);
    }
    return 1.0 - spread / PI;
}

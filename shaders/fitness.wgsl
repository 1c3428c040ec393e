// SPEC §7: the fitness term of one step for a group's headings.
// Twin: src/cpu/fitness.rs.

fn angular_distance(a: f32, b: f32) -> f32 {
    let d = abs(a - b);
    return select(d, TAU - d, d > PI);
}

// 1 − H_t/π: rows r in ascending order, each over c > r ascending.
fn alignment_term(headings: ptr<function, array<f32, ROBOTS>>) -> f32 {
    let n = ROBOTS;
    var spread = 0.0;
    for (var r = 0u; r < n; r++) {
        var row = 0.0;
        for (var c = r + 1u; c < n; c++) {
            let d = angular_distance((*headings)[r], (*headings)[c]);
            row = select(row + d, max(row, d), PARAMS.fitness_pairs == PAIRS_MAX);
        }
        spread = select(spread + row, max(spread, row), PARAMS.fitness_pairs == PAIRS_MAX);
    }
    if (PARAMS.fitness_pairs != PAIRS_MAX) {
        spread = spread / f32(n * (n - 1u) / 2u);
    }
    return 1.0 - spread / PI;
}

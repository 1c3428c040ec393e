// SPEC §7: the fitness term of one step for a group's headings.
// Twin: src/cpu/fitness.rs.

fn angular_distance(a: f32, b: f32) -> f32 {
    let d = abs(a - b);
    return select(d, TAU - d, d > PI);
}

// Adds one pair's (or one row's) spread to a running spread: the sum, or
// the largest under PAIRS_MAX.
fn fold_spread(spread: f32, d: f32) -> f32 {
    return select(spread + d, max(spread, d), PARAMS.fitness_pairs == PAIRS_MAX);
}

// Row r of the spread: over c > r ascending.
fn spread_row(headings: ptr<function, array<f32, ROBOTS>>, r: u32) -> f32 {
    var row = 0.0;
    for (var c = r + 1u; c < ROBOTS; c++) {
        row = fold_spread(row, angular_distance((*headings)[r], (*headings)[c]));
    }
    return row;
}

// 1 − H_t/π from the folded rows.
fn alignment_of(spread: f32) -> f32 {
    var h = spread;
    if (PARAMS.fitness_pairs != PAIRS_MAX) {
        h = h / f32(ROBOTS * (ROBOTS - 1u) / 2u);
    }
    return 1.0 - h / PI;
}

// 1 − H_t/π: rows r in ascending order, each over c > r ascending.
fn alignment_term(headings: ptr<function, array<f32, ROBOTS>>) -> f32 {
    var spread = 0.0;
    for (var r = 0u; r < ROBOTS; r++) {
        spread = fold_spread(spread, spread_row(headings, r));
    }
    return alignment_of(spread);
}

// SPEC §7: the fitness term of one step for a group's headings.
// Twin: src/cpu/fitness.rs. Each layout file defines `in_earshot(r, c)`
// from its geometry (the EARSHOT bit of the pair).

fn angular_distance(a: f32, b: f32) -> f32 {
    let d = abs(a - b);
    return select(d, TAU - d, d > PI);
}

// Pair r < c counts towards H_t: every pair, or under PAIRS_EARSHOT those
// in each other's earshot.
fn counts(r: u32, c: u32) -> bool {
    return PARAMS.fitness_pairs != PAIRS_EARSHOT || in_earshot(r, c);
}

// Adds one pair's (or one row's) spread to a running spread: the sum under
// PAIRS_MEAN, else the largest.
fn fold_spread(spread: f32, d: f32) -> f32 {
    return select(max(spread, d), spread + d, PARAMS.fitness_pairs == PAIRS_MEAN);
}

// Row r of the spread: over c > r ascending.
fn spread_row(headings: ptr<function, array<f32, ROBOTS>>, r: u32) -> f32 {
    var row = 0.0;
    for (var c = r + 1u; c < ROBOTS; c++) {
        if (counts(r, c)) {
            row = fold_spread(row, angular_distance((*headings)[r], (*headings)[c]));
        }
    }
    return row;
}

// 1 − H_t/π from the folded rows.
fn alignment_of(spread: f32) -> f32 {
    var h = spread;
    if (PARAMS.fitness_pairs == PAIRS_MEAN) {
        h = h / f32(ROBOTS * (ROBOTS - 1u) / 2u);
    }
    return 1.0 - h / PI;
}

// (sin x, cos x) for x in [0, 2π): Twin of `model::metrics::sin_cos`,
// operation for operation.
fn sin_cos_twin(x: f32) -> vec2<f32> {
    var j = u32(x * 1.2732395);
    j += j & 1u;
    let y = f32(j);
    let z = ((x - y * 0.78515625) - y * 2.4187565e-4) - y * 3.774895e-8;
    let zz = z * z;
    let s = ((-1.9515296e-4 * zz + 8.332161e-3) * zz - 1.6666655e-1) * zz * z + z;
    let c = ((2.4433157e-5 * zz - 1.3887316e-3) * zz + 4.1666646e-2) * zz * zz - 0.5 * zz + 1.0;
    switch ((j & 7u) / 2u) {
        case 0u: { return vec2<f32>(s, c); }
        case 1u: { return vec2<f32>(c, -s); }
        case 2u: { return vec2<f32>(-s, -c); }
        default: { return vec2<f32>(-c, s); }
    }
}

// R from the sums of cos θ and sin θ: Twin of `model::metrics::order_of`.
fn order_of(sum_cos: f32, sum_sin: f32) -> f32 {
    return sqrt(sum_cos * sum_cos + sum_sin * sum_sin) / f32(ROBOTS);
}

// The step's term: 1 − H_t/π (rows r in ascending order, each over c > r
// ascending), or R (cos and sin summed in index order).
fn alignment_term(headings: ptr<function, array<f32, ROBOTS>>) -> f32 {
    if (PARAMS.fitness_measure == MEASURE_ORDER) {
        var sum = vec2<f32>(0.0, 0.0);
        for (var r = 0u; r < ROBOTS; r++) {
            let sc = sin_cos_twin((*headings)[r]);
            sum = vec2<f32>(sum.x + sc.y, sum.y + sc.x);
        }
        return order_of(sum.x, sum.y);
    }
    var spread = 0.0;
    for (var r = 0u; r < ROBOTS; r++) {
        spread = fold_spread(spread, spread_row(headings, r));
    }
    return alignment_of(spread);
}

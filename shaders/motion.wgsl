// SPEC §10: robots that drive. The per-step geometry, the kinematics, the
// collisions and K, operation for operation as src/model/motion.rs (its
// twin) writes them, so that CPU and GPU compute the same bits.

// SPEC §10 atan2(y, x) in [−π, π]: Cephes' atanf on the ratio of the
// smaller to the larger magnitude.
fn atan2_twin(y: f32, x: f32) -> f32 {
    let ax = abs(x);
    let ay = abs(y);
    if (ax == 0.0 && ay == 0.0) {
        return 0.0;
    }
    let swap = ay > ax;
    let n = select(ay, ax, swap);
    let m = select(ax, ay, swap);
    var b = 0.0;
    var t = n / m;
    if (n > 0.41421357 * m) {
        b = 0.7853982;
        t = (n - m) / (n + m);
    }
    let w = t * t;
    var a = b + ((((8.0537446e-2 * w - 1.3877685e-1) * w + 1.9977711e-1) * w - 3.3332950e-1) * w * t + t);
    if (swap) {
        a = 1.5707964 - a;
    }
    if (x < 0.0) {
        a = 3.1415927 - a;
    }
    if (y < 0.0) {
        a = -a;
    }
    return a;
}

// Sender s as receiver r sees it: the offset and its square length.
struct Offset {
    dx: f32,
    dy: f32,
    d2: f32,
}

fn offset_between(r: vec2<f32>, s: vec2<f32>) -> Offset {
    let dx = s.x - r.x;
    let dy = s.y - r.y;
    return Offset(dx, dy, dx * dx + dy * dy);
}

// Third robot k hides s from r.
fn hidden_by(o: Offset, r: vec2<f32>, k: vec2<f32>) -> bool {
    let ex = k.x - r.x;
    let ey = k.y - r.y;
    let p = ex * o.dx + ey * o.dy;
    let q = ex * o.dy - ey * o.dx;
    return 0.0 < p && p < o.d2 && q * q < PARAMS.body_radius2_m2 * o.d2;
}

// The pair of this step's geometry, as section 3's tables hold it.
fn drive_pair(o: Offset) -> Pair {
    let d = sqrt(o.d2);
    let loss = PARAMS.loss_near + PARAMS.loss_span * clamp((d - PARAMS.loss_near_m) * PARAMS.loss_slope, 0.0, 1.0);
    return Pair(d, atan2_twin(o.dy, o.dx), loss, EARSHOT);
}

fn wrap_tau(theta: f32) -> f32 {
    var h = theta;
    if (h < 0.0) {
        h += TAU;
    }
    if (h >= TAU) {
        h -= TAU;
    }
    return h;
}

// SPEC §11 "Proximity sensors". A gap of NO_BODY: no body seen (the CPU
// path's infinity; every real gap is below P + σ_p).
const NO_BODY: f32 = 3.0e38;

fn no_bodies() -> array<f32, 8> {
    return array<f32, 8>(NO_BODY, NO_BODY, NO_BODY, NO_BODY, NO_BODY, NO_BODY, NO_BODY, NO_BODY);
}

// The robot at `me` heading `heading` sees the body at `other`: where its
// gap is under P + σ_p, it lowers the nearest gap of each sensor whose
// aperture holds its bearing.
fn see_body(gaps: ptr<function, array<f32, 8>>, me: vec2<f32>, heading: f32, other: vec2<f32>) {
    let o = offset_between(me, other);
    let gap = sqrt(o.d2) - PARAMS.contact_m;
    if (gap >= PARAMS.proximity_reach_m) {
        return;
    }
    let phi = wrap_pi(atan2_twin(o.dy, o.dx) - heading);
    for (var j = 0u; j < 8u; j++) {
        if (angular_distance(phi, sensor_bearing_rad[j]) < PARAMS.proximity_aperture_rad) {
            (*gaps)[j] = min((*gaps)[j], gap);
        }
    }
}

fn proximity_reading(gap: f32, u: u32) -> f32 {
    if (gap >= NO_BODY) {
        return 0.0;
    }
    let n = (2.0 * unit(u) - 1.0) * PARAMS.proximity_noise_m;
    return min(max(1.0 - (gap + n) / PARAMS.proximity_m, 0.0), 1.0);
}

// Robot r's readings x_1..x_8 at step t from the nearest gaps.
fn proximity_readings(gaps: array<f32, 8>, key: TrialKey, t: u32, r: u32) -> array<f32, 8> {
    var x: array<f32, 8>;
    for (var h = 0u; h < 2u; h++) {
        let d = prox_draw(key, t, r, h);
        x[4u * h] = proximity_reading(gaps[4u * h], d.x);
        x[4u * h + 1u] = proximity_reading(gaps[4u * h + 1u], d.y);
        x[4u * h + 2u] = proximity_reading(gaps[4u * h + 2u], d.z);
        x[4u * h + 3u] = proximity_reading(gaps[4u * h + 3u], d.w);
    }
    return x;
}

// SPEC §11: the forward step V_t of a robot whose speed output reads `speed`.
fn forward_step(speed: f32) -> f32 {
    return select(PARAMS.step_m, PARAMS.step_m * speed, PARAMS.speed_output != 0u);
}

// SPEC §10 "Kinematics": the robot's heading after the step; returns its
// proposal, `v` (`forward_step`) ahead.
fn drive_robot(robot: ptr<function, Robot>, command: f32, x: u32, v: f32) -> vec2<f32> {
    let c = noisy_command(command, x);
    let a = PARAMS.steer_share * c;
    let turn = (((2.0 * a) * PARAMS.max_wheel_speed_m_s) / PARAMS.axle_m) * PARAMS.dt_s;
    let sc = sin_cos_twin(wrap_tau((*robot).heading + 0.5 * turn));
    (*robot).heading = wrap_tau((*robot).heading + turn);
    return vec2<f32>((*robot).x + v * sc.y, (*robot).y + v * sc.x);
}

fn distance2(a: vec2<f32>, b: vec2<f32>) -> f32 {
    let u = a.x - b.x;
    let v = a.y - b.y;
    return u * u + v * v;
}

// SPEC §10 "Collisions": `mine` is blocked by a robot at `other` proposing `theirs`.
fn blocks(mine: vec2<f32>, other: vec2<f32>, theirs: vec2<f32>) -> bool {
    return distance2(mine, other) < PARAMS.contact2_m2 || distance2(mine, theirs) < PARAMS.contact2_m2;
}

// Sender s at offset o as a candidate of this step's geometry, ranked by
// distance (SPEC §10).
fn nearby(s: u32, sender: Signal, o: Offset) -> Candidate {
    return Candidate(s, sender, drive_pair(o), vec2<u32>(bitcast<u32>(o.d2), s));
}

// Φ of SPEC §10 from the sums of the moves over the second half.
fn travel(dx: f32, dy: f32) -> f32 {
    if (PARAMS.step_m == 0.0) {
        return 0.0;
    }
    let most = (f32(ROBOTS) * PARAMS.step_m) * f32(chunk.steps / 2u);
    return min(1.0, sqrt(dx * dx + dy * dy) / most);
}

// SPEC §5 step 4: the robot turns on the spot. Twin: src/cpu/kinematics.rs.

// The command c' of SPEC §5 step 4: motor noise added to the command or
// scaling it (SPEC §9.8), clamped to [−1, 1] as the CPU's selects do (a
// NaN stays NaN). Twin: `noisy_command` in src/cpu/kinematics.rs.
fn noisy_command(command: f32, x: u32) -> f32 {
    let noise = (unit(x) * 2.0 - 1.0) * PARAMS.motor_noise;
    var c = command + noise;
    if (PARAMS.motor_noise_kind == NOISE_MULTIPLICATIVE) {
        c = command * (1.0 + noise);
    }
    if (c < -1.0) {
        c = -1.0;
    }
    if (c > 1.0) {
        c = 1.0;
    }
    return c;
}

fn turn(heading: f32, command: f32, x: u32) -> f32 {
    let c = noisy_command(command, x);
    let omega = ((2.0 * c) * PARAMS.max_wheel_speed_m_s) / PARAMS.axle_m;
    var theta = heading + omega * PARAMS.dt_s;
    if (theta < 0.0) {
        theta += TAU;
    }
    if (theta >= TAU) {
        theta -= TAU;
    }
    return theta;
}

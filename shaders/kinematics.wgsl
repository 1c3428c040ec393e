// SPEC §5 step 4: the robot turns on the spot. Twin: src/cpu/kinematics.rs.

fn turn(heading: f32, command: f32, x: u32) -> f32 {
    let noise = PARAMS.motor_noise * (2.0 * unit(x) - 1.0);
    var c = command + noise;
    if (PARAMS.motor_noise_kind == NOISE_MULTIPLICATIVE) {
        c = command * (1.0 + noise);
    }
    c = clamp(c, -1.0, 1.0);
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

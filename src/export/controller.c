/* @SOURCE@: SPEC §4, one forward-Euler step of the CTRNN, as the
 * gpu-align CPU path computes it (src/cpu/ctrnn.rs). Exported from @ORIGIN@. */
#include "@HEADER@"

/* Weights: input j to inter i at [j * @INTER_NEURONS@ + i], inter j to inter i at
 * [j * @INTER_NEURONS@ + i], inter j to output i at [j * @OUTPUT_NEURONS@ + i]. */
@INPUT_WEIGHT@@INTER_WEIGHT@@OUTPUT_WEIGHT@/* k = dt / tau. */
@INTER_RATE@@OUTPUT_RATE@@INTER_BIAS@static const float OUTPUT_BIAS = @OUTPUT_BIAS@;
@INPUT_CONSTANTS@/* e-puck motor steps per second at |c| = 1. */
static const float MAX_STEPS_S = @MAX_STEPS_S@;

typedef union { float f; uint32_t u; } bits32;

/* e^x, straight-line f32 (src/model/sigmoid.rs): Cody-Waite reduction,
 * Cephes' polynomial, the power of two from the exponent bits. */
static float exp_twin(float x) {
    const float rounder = @ROUND@; /* 1.5 * 2^23 */
    bits32 t, scale;
    float n, r, p, y;
    if (x < @LOW@) x = @LOW@;
    if (x > @HIGH@) x = @HIGH@;
    t.f = x * @LOG2_E@ + rounder;
    n = t.f - rounder;
    r = (x - n * @LN2_HI@) - n * @LN2_LO@;
    p = @C0@;
    p = p * r + @C1@;
    p = p * r + @C2@;
    p = p * r + @C3@;
    p = p * r + @C4@;
    p = p * r + @C5@;
    y = p * (r * r) + r + 1.0f;
    scale.u = (uint32_t)((int32_t)t.u - (int32_t)@ROUND_BITS@ + 127) << 23;
    return y * scale.f;
}

static float sigmoid(float x) {
    return 1.0f / (1.0f + exp_twin(-x));
}

/* A wheel's speed v in [-1, 1] of the most as motor steps/s, rounded
 * half away from zero. */
static int16_t wheel_steps(float v) {
    const float x = v * MAX_STEPS_S;
    return (int16_t)(v >= 0.0f ? x + 0.5f : x - 0.5f);
}

void gpu_align_init(gpu_align_state *state) {
@ZEROS@}

@INTEGRATE@gpu_align_output gpu_align_step(@STEP_PARAMETERS@) {
    float input_rate[@INPUT_NEURONS@], inter_rate[@INTER_NEURONS@], o[@OUTPUT_NEURONS@];
    const float *emit_on;
    gpu_align_output out;
    int i, j;
@INPUT_STEP@    /* Synchronous: every right-hand side sees the potentials from before the update. */
    for (j = 0; j < @INTER_NEURONS@; j++) inter_rate[j] = sigmoid(state->inter[j] + INTER_BIAS[j]);
    for (i = 0; i < @INTER_NEURONS@; i++) {
        float rhs = INPUT_WEIGHT[i] * input_rate[0];
        float y;
        for (j = 1; j < @INPUT_NEURONS@; j++) rhs = rhs + INPUT_WEIGHT[j * @INTER_NEURONS@ + i] * input_rate[j];
        for (j = 0; j < @INTER_NEURONS@; j++) rhs = rhs + INTER_WEIGHT[j * @INTER_NEURONS@ + i] * inter_rate[j];
        y = state->inter[i];
        state->inter[i] = y + INTER_RATE[i] * (rhs - y);
    }
    for (i = 0; i < @OUTPUT_NEURONS@; i++) {
        float rhs = OUTPUT_WEIGHT[i] * inter_rate[0];
        float y;
        for (j = 1; j < @INTER_NEURONS@; j++) rhs = rhs + OUTPUT_WEIGHT[j * @OUTPUT_NEURONS@ + i] * inter_rate[j];
        y = state->output[i];
        state->output[i] = y + OUTPUT_RATE[i] * (rhs - y);
    }
    for (i = 0; i < @OUTPUT_NEURONS@; i++) o[i] = sigmoid(state->output[i] + OUTPUT_BIAS);

    out.command = o[0] * 2.0f - 1.0f;
@WHEELS@
    emit_on = @EMIT_ON@
    out.emit = emit_on[1] > 0.5f;
    out.message = (uint8_t)((emit_on[2] > 0.5f) | ((emit_on[3] > 0.5f) << 1) | ((emit_on[4] > 0.5f) << 2));
    return out;
}
@HELPERS@
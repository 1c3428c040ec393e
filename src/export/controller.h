/* @HEADER@: an evolved CTRNN controller for the e-puck (SPEC §4).
 * Exported by gpu-align @VERSION@ from @ORIGIN@.
 * C99, no dependencies, no libm, no allocation. Compile with
 * -ffp-contract=off (no fused multiply-add) on a target whose float
 * arithmetic is IEEE single precision (FLT_EVAL_METHOD 0: x86-64 SSE, ARM
 * VFP), and it computes the simulator's floats bit for bit. */
#ifndef GPU_ALIGN_CONTROLLER_H
#define GPU_ALIGN_CONTROLLER_H

#include <stdint.h>

/* The control step the network was evolved with: call gpu_align_step once
 * every period. */
#define GPU_ALIGN_PERIOD_MS @PERIOD_MS@

/* What the network takes and gives beyond the paper's (SPEC section 11),
 * 1 where this network has it: graded sensor inputs (channel.sensing =
 * range), the proximity inputs P1..P8, the speed output. */
#define GPU_ALIGN_RANGE @RANGE@
#define GPU_ALIGN_PROXIMITY @PROXIMITY@
#define GPU_ALIGN_SPEED_OUTPUT @SPEED_OUTPUT@

/* The network's state: the cell potentials. */
typedef struct {
    float inter[@INTER_NEURONS@];
    float output[@OUTPUT_NEURONS@];
    /* The input neurons', where they integrate (config input_tau_s). */
    float input[@INPUT_NEURONS@];
} gpu_align_state;

/* What one step decides. */
typedef struct {
    /* The network's command c in [-1, 1]: @COMMAND@ */
    float command;
@SPEED_FIELD@    /* The wheels' speeds as e-puck motor speeds, in steps per second. */
    int16_t right_steps_s;
    int16_t left_steps_s;
    /* 1: emit a signal during the next step (the one after this call). */
    uint8_t emit;
    /* That signal's 3 message bits: bit 0 is m1. */
    uint8_t message;
} gpu_align_output;

/* Every potential 0: the state at the start of a trial. */
void gpu_align_init(gpu_align_state *state);

/* The sensors, bit i or entry i for infrared sensor S(i+1), the e-puck's
 * IR(i). Bearings are counter-clockwise from the heading, seen from
 * above: S1 = IR0 at -17 degrees (front right), ... S8 = IR7 at +17
 * (front left). message: the 3 bits of the nearest sender's signal
 * received this step, bit 0 = M1; when nothing was received, the bits
 * held from the last step that received one (all 0 until the first
 * signal). */
@STEP_DECLARATION@
@HELPERS@
#endif

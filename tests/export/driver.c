/* Drives an exported controller (gpu-align export) for tests/suite/export.rs:
 * argv[1] robots; each line of standard input is one robot's step, the
 * robots of a step in turn: "sensors message" in decimal, or where the
 * network takes graded inputs (SPEC section 11) the sensors as 8 f32 bit
 * patterns in hex under range sensing, and then the 8 proximity inputs'
 * bit patterns where it has them. Prints per line "command-bits right left
 * emit message", and the speed output's bits under it (f32 bits in hex). */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gpu_align_controller.h"

#define GRADED (GPU_ALIGN_RANGE || GPU_ALIGN_PROXIMITY)

static float from_bits(uint32_t bits) {
    float x;
    memcpy(&x, &bits, sizeof x);
    return x;
}

/* Reads 8 f32 bit patterns into x: 1 where all 8 were read. */
static int read_levels(float *x) {
    uint32_t bits;
    int j;
    for (j = 0; j < 8; j++) {
        if (scanf("%" SCNx32, &bits) != 1) return 0;
        x[j] = from_bits(bits);
    }
    return 1;
}

/* Reads one robot's step into its inputs and steps it: 1 where a whole
 * line was read. */
static int step(gpu_align_state *state, gpu_align_output *out) {
    unsigned message;
#if GRADED
    gpu_align_inputs in;
#if GPU_ALIGN_RANGE
    if (!read_levels(in.sensor)) return 0;
#else
    unsigned sensors;
    if (scanf("%u", &sensors) != 1) return 0;
    in.sensors = (uint8_t)sensors;
#endif
    if (scanf("%u", &message) != 1) return 0;
    in.message = (uint8_t)message;
#if GPU_ALIGN_PROXIMITY
    if (!read_levels(in.proximity)) return 0;
#endif
    *out = gpu_align_step(state, &in);
#else
    unsigned sensors;
    (void)read_levels;
    if (scanf("%u %u", &sensors, &message) != 2) return 0;
    *out = gpu_align_step(state, (uint8_t)sensors, (uint8_t)message);
#endif
    return 1;
}

int main(int argc, char **argv) {
    long robots = argc > 1 ? strtol(argv[1], NULL, 10) : 0;
    gpu_align_state *states;
    gpu_align_output out;
    long line = 0, r;
    if (robots < 1) {
        fprintf(stderr, "usage: %s ROBOTS < inputs\n", argv[0]);
        return 2;
    }
    states = malloc(sizeof *states * (size_t)robots);
    if (!states) return 1;
    for (r = 0; r < robots; r++) gpu_align_init(&states[r]);
    while (step(&states[line % robots], &out)) {
        uint32_t bits;
        memcpy(&bits, &out.command, sizeof bits);
        printf("%08" PRIx32 " %d %d %u %u", bits, out.right_steps_s, out.left_steps_s,
               (unsigned)out.emit, (unsigned)out.message);
#if GPU_ALIGN_SPEED_OUTPUT
        memcpy(&bits, &out.speed, sizeof bits);
        printf(" %08" PRIx32, bits);
#endif
        printf("\n");
        line++;
    }
    free(states);
    return 0;
}

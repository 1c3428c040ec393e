/* Drives an exported controller (gpu-align export) for tests/suite/export.rs:
 * argv[1] robots; each line of standard input is one robot's step,
 * "sensors message" in decimal, the robots of a step in turn. Prints per
 * line "command-bits right left emit message" (the command's f32 bits in
 * hex). */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gpu_align_controller.h"

int main(int argc, char **argv) {
    long robots = argc > 1 ? strtol(argv[1], NULL, 10) : 0;
    gpu_align_state *states;
    unsigned sensors, message;
    long line = 0, r;
    if (robots < 1) {
        fprintf(stderr, "usage: %s ROBOTS < inputs\n", argv[0]);
        return 2;
    }
    states = malloc(sizeof *states * (size_t)robots);
    if (!states) return 1;
    for (r = 0; r < robots; r++) gpu_align_init(&states[r]);
    while (scanf("%u %u", &sensors, &message) == 2) {
        gpu_align_output out = gpu_align_step(&states[line % robots], (uint8_t)sensors, (uint8_t)message);
        uint32_t bits;
        memcpy(&bits, &out.command, sizeof bits);
        printf("%08" PRIx32 " %d %d %u %u\n", bits, out.right_steps_s, out.left_steps_s,
               (unsigned)out.emit, (unsigned)out.message);
        line++;
    }
    free(states);
    return 0;
}

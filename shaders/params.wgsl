// The constants every stage reads. `struct Params`, its selector constants
// (MEDIUM_IDEAL, …), the model's `const PARAMS`, ROBOTS and WORKGROUP come
// ahead of this file, written by src/gpu/shaders.rs from
// src/model/params.rs, the one list of the model's parameters.

const PI: f32 = 3.14159265358979323846;
const TAU: f32 = 6.28318530717958647692;

#version 450 core
// Bit v_bit into an R32UI target; with GL_COLOR_LOGIC_OP = GL_OR every silhouette of the batch keeps its own bit.

flat in uint v_bit;
layout(location = 0) out uint o_bits;

void main() { o_bits = 1u << v_bit; }

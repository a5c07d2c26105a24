#version 330
// Scene meshes: local-space triangles placed by a per-draw model matrix (USD row-vector matrices are
// uploaded as-is, so GLSL sees their transpose and `M * v` computes USD's `v · M`).
uniform mat4 u_mvp;
uniform mat4 u_model;
in vec3 in_pos;
in vec3 in_norm;
out vec3 v_norm;
void main() {
    vec4 world = u_model * vec4(in_pos, 1.0);
    v_norm = mat3(u_model) * in_norm;
    gl_Position = u_mvp * world;
}

#version 330
// Overlays are built in window pixels (origin bottom-left, y up) by viewer/geometry.py.
uniform vec2 u_size;
in vec2 in_pos;
in vec4 in_color;
out vec4 v_color;
void main() {
    v_color = in_color;
    gl_Position = vec4(in_pos / u_size * 2.0 - 1.0, 0.0, 1.0);
}

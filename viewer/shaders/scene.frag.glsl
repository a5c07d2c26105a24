#version 330
// Simple two-sided shading: a key light and a fill from the view direction, so every gprim reads.
uniform vec3 u_color;
uniform float u_alpha;
uniform vec3 u_key;
uniform vec3 u_eye;
in vec3 v_norm;
out vec4 f_color;
void main() {
    vec3 n = normalize(v_norm);
    float key = abs(dot(n, normalize(u_key)));
    float fill = abs(dot(n, normalize(u_eye)));
    vec3 c = u_color * (0.28 + 0.5 * key + 0.32 * fill);
    f_color = vec4(c, u_alpha);
}

"""Dear ImGui's platform and renderer halves for the viewer: GLFW input in, draw data out through moderngl.

Hand-written, not imgui-bundle's ``python_backends.glfw_backend.GlfwRenderer``: that backend draws
through PyOpenGL, whose import alone costs the viewer's start 0.3–0.7 s, while
the viewer already has moderngl loaded. Both halves are ports of imgui-bundle 1.93's pure-Python
backends (``glfw_backend.py``, ``opengl_backend_programmable.py``, ``opengl_base_backend.py``) and,
where those differ from Dear ImGui's own C++ backend (``imgui_impl_opengl3.cpp``), follow the C++
one: the projection and clip rectangles come from the draw data's display position and framebuffer
scale, commands whose clip rectangle is empty are skipped, and texture requests follow
``ImGuiBackendFlags_RendererHasTextures`` (the font atlas is created, grown and destroyed through
``ImTextureData``). Only what the viewer needs is here: no gamepad, cursor shapes or viewports.

The input half installs no GLFW callbacks: the viewer installs its own and calls these methods from
them (``keyboard_callback`` and so on, named as in imgui-bundle's backend) before it decides what an
event means to the scene.
"""

from __future__ import annotations

import ctypes
from typing import Any

import moderngl
import numpy as np

VERTEX_SHADER = """
#version 330
uniform mat4 ProjMtx;
in vec2 Position;
in vec2 UV;
in vec4 Color;
out vec2 Frag_UV;
out vec4 Frag_Color;
void main() {
    Frag_UV = UV;
    Frag_Color = Color;
    gl_Position = ProjMtx * vec4(Position.xy, 0, 1);
}
"""

FRAGMENT_SHADER = """
#version 330
uniform sampler2D Texture;
in vec2 Frag_UV;
in vec4 Frag_Color;
out vec4 Out_Color;
void main() {
    Out_Color = Frag_Color * texture(Texture, Frag_UV.st);
}
"""

# GLFW key names whose imgui.Key member is spelled differently (the rest: KEY_A -> a, KEY_F1 -> f1,
# KEY_0 -> _0, KEY_KP_0 -> keypad0, KEY_TAB -> tab); the table of imgui-bundle's glfw_backend._map_keys
KEY_NAMES = {
    "LEFT": "left_arrow", "RIGHT": "right_arrow", "UP": "up_arrow", "DOWN": "down_arrow",
    "KP_ENTER": "keypad_enter", "KP_DECIMAL": "keypad_decimal", "KP_DIVIDE": "keypad_divide",
    "KP_MULTIPLY": "keypad_multiply", "KP_SUBTRACT": "keypad_subtract", "KP_ADD": "keypad_add", "KP_EQUAL": "keypad_equal",
    "LEFT_CONTROL": "left_ctrl", "RIGHT_CONTROL": "right_ctrl",
}
PLAIN_KEYS = (
    "TAB BACKSPACE ENTER ESCAPE INSERT DELETE SPACE PAGE_UP PAGE_DOWN HOME END "
    "LEFT_SHIFT RIGHT_SHIFT LEFT_ALT RIGHT_ALT LEFT_SUPER RIGHT_SUPER "
    "APOSTROPHE COMMA MINUS PERIOD SLASH SEMICOLON EQUAL LEFT_BRACKET BACKSLASH RIGHT_BRACKET GRAVE_ACCENT "
    "CAPS_LOCK SCROLL_LOCK NUM_LOCK PRINT_SCREEN PAUSE MENU"
).split()


def key_map(glfw: Any, imgui: Any) -> dict[int, Any]:
    """GLFW key code -> ``imgui.Key``: the same keys imgui-bundle's GLFW backend maps."""
    names = dict(KEY_NAMES)
    names.update({k: k.lower() for k in PLAIN_KEYS})
    names.update({chr(c): chr(c).lower() for c in range(ord("A"), ord("Z") + 1)})
    names.update({str(d): f"_{d}" for d in range(10)})
    names.update({f"KP_{d}": f"keypad{d}" for d in range(10)})
    names.update({f"F{n}": f"f{n}" for n in range(1, 13)})
    return {getattr(glfw, f"KEY_{g}"): getattr(imgui.Key, k) for g, k in names.items()}


class ImguiRenderer:
    """Draws ImGui's draw data with moderngl into the current framebuffer (opengl_backend_programmable.py's job).

    Create it after ``imgui.create_context()`` with ``ctx`` current: it owns the program, the stream
    buffers and the textures imgui asks for (the font atlas), and tells imgui it takes texture requests.
    """

    def __init__(self, ctx: Any, imgui: Any) -> None:
        self.ctx, self.imgui = ctx, imgui
        io, pio = imgui.get_io(), imgui.get_platform_io()
        self.program = ctx.program(vertex_shader=VERTEX_SHADER, fragment_shader=FRAGMENT_SHADER)
        self.program["Texture"].value = 0
        self.vbo = ctx.buffer(reserve=64 * 1024, dynamic=True)
        self.ibo = ctx.buffer(reserve=32 * 1024, dynamic=True)
        # ImDrawVert: pos 2 floats, uv 2 floats, colour 4 normalized bytes (imgui.VERTEX_SIZE, 20 bytes)
        assert imgui.VERTEX_SIZE == 20 and imgui.VERTEX_BUFFER_UV_OFFSET == 8 and imgui.VERTEX_BUFFER_COL_OFFSET == 16
        self.vao = ctx.vertex_array(self.program, [(self.vbo, "2f 2f 4f1", "Position", "UV", "Color")],
                                    index_buffer=self.ibo, index_element_size=imgui.INDEX_SIZE)
        self.textures: dict[int, Any] = {}  # ImTextureID (the texture's GL name) -> moderngl.Texture
        io.backend_flags |= imgui.BackendFlags_.renderer_has_textures
        max_size = int(ctx.info["GL_MAX_TEXTURE_SIZE"])
        pio.renderer_texture_max_width = max_size
        pio.renderer_texture_max_height = max_size

    def render(self, draw_data: Any) -> None:
        """Draw one frame's ImGui draw data over what the current framebuffer holds (the window's, with its viewport)."""
        self._update_textures(draw_data)
        ctx, imgui = self.ctx, self.imgui
        dw, dh = draw_data.display_size.x, draw_data.display_size.y
        sx, sy = draw_data.framebuffer_scale.x, draw_data.framebuffer_scale.y
        fb_w, fb_h = int(dw * sx), int(dh * sy)
        if fb_w <= 0 or fb_h <= 0:
            return
        ox, oy = draw_data.display_pos.x, draw_data.display_pos.y
        left, right, top, bottom = ox, ox + dw, oy, oy + dh  # points, y down: imgui's orthographic projection
        self.program["ProjMtx"].write(np.array([
            2.0 / (right - left), 0.0, 0.0, 0.0,
            0.0, 2.0 / (top - bottom), 0.0, 0.0,
            0.0, 0.0, -1.0, 0.0,
            (right + left) / (left - right), (top + bottom) / (bottom - top), 0.0, 1.0,
        ], dtype="f4"))
        last_viewport = ctx.viewport
        ctx.viewport = (0, 0, fb_w, fb_h)
        ctx.enable(moderngl.BLEND)
        ctx.blend_equation = moderngl.FUNC_ADD
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        vsize, isize = imgui.VERTEX_SIZE, imgui.INDEX_SIZE
        bound = None
        try:
            for cl in draw_data.cmd_lists:
                self._upload(self.vbo, cl.vtx_buffer.data_address(), cl.vtx_buffer.size() * vsize)
                self._upload(self.ibo, cl.idx_buffer.data_address(), cl.idx_buffer.size() * isize)
                for cmd in cl.cmd_buffer:
                    x0, y0, x1, y1 = cmd.clip_rect
                    x0, y0, x1, y1 = (x0 - ox) * sx, (y0 - oy) * sy, (x1 - ox) * sx, (y1 - oy) * sy
                    if x1 <= x0 or y1 <= y0 or cmd.elem_count == 0:
                        continue
                    tid = cmd.get_tex_id()
                    if tid != bound:
                        tex = self.textures.get(tid)
                        if tex is None:
                            continue
                        tex.use(0)
                        bound = tid
                    ctx.scissor = (int(x0), int(fb_h - y1), int(x1 - x0), int(y1 - y0))
                    self.vao.render(moderngl.TRIANGLES, vertices=cmd.elem_count, first=cmd.idx_offset)
        finally:
            ctx.scissor = None
            ctx.disable(moderngl.BLEND)
            ctx.viewport = last_viewport

    @staticmethod
    def _upload(buf: Any, address: int, nbytes: int) -> None:
        """Replace a stream buffer's contents with ``nbytes`` at ``address`` (orphaned first, as glBufferData does)."""
        if nbytes > buf.size:
            buf.orphan(max(nbytes, 2 * buf.size))
        else:
            buf.orphan()
        if nbytes:
            buf.write((ctypes.c_ubyte * nbytes).from_address(address))

    def _update_textures(self, draw_data: Any) -> None:
        """Honour ImGuiBackendFlags_RendererHasTextures: create, update or destroy what imgui asks for."""
        texs = draw_data.textures
        for tex in texs if texs is not None else self.imgui.get_platform_io().textures:
            if tex.status != self.imgui.ImTextureStatus.ok:
                self._update_texture(tex)

    def _update_texture(self, tex: Any) -> None:
        """One ImTextureData request (a port of ImGui_ImplOpenGL3_UpdateTexture, as opengl_base_backend.py has it)."""
        status = self.imgui.ImTextureStatus
        if tex.status == status.want_create:
            assert tex.format == self.imgui.ImTextureFormat.rgba32
            # bilinear sampling, as imgui's baked lines need; clamped at the edges
            t = self.ctx.texture((tex.width, tex.height), 4, data=tex.get_pixels_array(), alignment=1)
            t.filter = (moderngl.LINEAR, moderngl.LINEAR)
            t.repeat_x = t.repeat_y = False
            self.textures[t.glo] = t
            tex.set_tex_id(t.glo)
            tex.set_status(status.ok)
        elif tex.status == status.want_updates:
            t = self.textures[tex.tex_id]
            pixels = tex.get_pixels_array().reshape(tex.height, tex.width, tex.bytes_per_pixel)
            for r in tex.updates:  # only regions never drawn from before
                block = np.ascontiguousarray(pixels[r.y:r.y + r.h, r.x:r.x + r.w])
                t.write(block, viewport=(r.x, r.y, r.w, r.h), alignment=1)
            tex.set_status(status.ok)
        elif tex.status == status.want_destroy:
            t = self.textures.pop(tex.tex_id, None)
            if t is not None:
                t.release()
            tex.set_tex_id(0)
            tex.set_status(status.destroyed)

    def shutdown(self) -> None:
        """Free the textures imgui holds only for this renderer, and the buffers and program."""
        imgui = self.imgui
        for tex in imgui.get_platform_io().textures:
            if tex.ref_count == 1:
                tex.set_status(imgui.ImTextureStatus.want_destroy)
                self._update_texture(tex)
        imgui.get_io().backend_flags &= ~imgui.BackendFlags_.renderer_has_textures
        for t in self.textures.values():
            t.release()
        self.textures.clear()
        for o in (self.vao, self.vbo, self.ibo, self.program):
            o.release()


class ImguiGlfw:
    """ImGui on one GLFW window and its moderngl context: feed it the window's events, then ``render`` each frame's draw data.

    Create it with the window's context current, after ``imgui.create_context()``; ``render`` and
    ``shutdown`` are its ``ImguiRenderer``'s (``shutdown`` on the thread whose context is current).
    """

    def __init__(self, window: Any, ctx: Any, glfw: Any, imgui: Any) -> None:
        self.window, self.glfw, self.imgui = window, glfw, imgui
        self.io = io = imgui.get_io()
        self.key_map = key_map(glfw, imgui)
        self._mods = {
            imgui.Key.left_ctrl: imgui.Key.mod_ctrl, imgui.Key.right_ctrl: imgui.Key.mod_ctrl,
            imgui.Key.left_shift: imgui.Key.mod_shift, imgui.Key.right_shift: imgui.Key.mod_shift,
            imgui.Key.left_alt: imgui.Key.mod_alt, imgui.Key.right_alt: imgui.Key.mod_alt,
            imgui.Key.left_super: imgui.Key.mod_super, imgui.Key.right_super: imgui.Key.mod_super,
        }
        self._gui_time: float | None = None
        io.delta_time = 1.0 / 60.0
        io.display_size = imgui.ImVec2(*glfw.get_framebuffer_size(window))
        pio = imgui.get_platform_io()
        pio.platform_get_clipboard_text_fn = self._get_clipboard
        pio.platform_set_clipboard_text_fn = self._set_clipboard

        self.renderer = ImguiRenderer(ctx, imgui)

    def render(self, draw_data: Any) -> None:
        """Draw the frame's draw data into the window (``ImguiRenderer.render``)."""
        self.renderer.render(draw_data)

    def shutdown(self) -> None:
        """Free the GL objects (``ImguiRenderer.shutdown``)."""
        self.renderer.shutdown()

    # glfw_backend.py's callbacks, called by the viewer's own
    def _get_clipboard(self, _ctx: Any) -> str:
        s = self.glfw.get_clipboard_string(self.window)
        return s.decode() if s else ""

    def _set_clipboard(self, _ctx: Any, text: str) -> None:
        self.glfw.set_clipboard_string(self.window, text)

    def keyboard_callback(self, window: Any, key: int, scancode: int, action: int, mods: int) -> None:
        """A key went down or up: imgui's key and, for a modifier, its mod_* key too."""
        k = self.key_map.get(key)
        if k is None:
            return
        down = action != self.glfw.RELEASE
        self.io.add_key_event(k, down)
        mod = self._mods.get(k)
        if mod is not None:
            self.io.add_key_event(mod, down)

    def char_callback(self, window: Any, char: int) -> None:
        """A typed character (text fields)."""
        if 0 < char < 0x10000:
            self.io.add_input_character(char)

    def mouse_callback(self, window: Any, x: float, y: float) -> None:
        """The pointer moved: where it is now, or nowhere while the window has no focus (as imgui-bundle's backend)."""
        glfw = self.glfw
        if glfw.get_window_attrib(self.window, glfw.FOCUSED):
            px, py = glfw.get_cursor_pos(self.window)
            self.io.add_mouse_pos_event(px, py)
        else:
            self.io.add_mouse_pos_event(-1, -1)

    def mouse_button_callback(self, window: Any, button: int, action: int, mods: int) -> None:
        """A mouse button went down or up."""
        self.io.add_mouse_button_event(button, action == self.glfw.PRESS)

    def scroll_callback(self, window: Any, dx: float, dy: float) -> None:
        """The wheel turned."""
        self.io.add_mouse_wheel_event(dx, dy)

    def process_inputs(self) -> None:
        """Before ``imgui.new_frame``: the window's size in screen coordinates, its framebuffer's scale and the time since the last frame."""
        glfw, io = self.glfw, self.io
        w, h = glfw.get_window_size(self.window)
        fw, fh = glfw.get_framebuffer_size(self.window)
        io.display_size = self.imgui.ImVec2(w, h)
        io.display_framebuffer_scale = self.imgui.ImVec2(fw / w, fh / h) if w and h else self.imgui.ImVec2(1.0, 1.0)
        now = glfw.get_time()
        dt = now - self._gui_time if self._gui_time else 1.0 / 60.0
        io.delta_time = dt if dt > 0.0 else 1.0 / 1000.0
        self._gui_time = now

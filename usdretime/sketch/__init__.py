"""The Sketch model and its file formats (pxr-free: the devices record into it)."""

from usdretime.sketch.model import MAX_BYTES, Sketch, check_sketch_output, dumps_sketch, make_sketch, read_sketch, sketch_from_dict, write_sketch

__all__ = ["MAX_BYTES", "Sketch", "check_sketch_output", "dumps_sketch", "make_sketch", "read_sketch", "sketch_from_dict", "write_sketch"]

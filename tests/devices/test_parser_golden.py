"""Golden byte strings built by hand from the drivers' own layouts (quoted beside each), decoded by our parsers."""

from __future__ import annotations

import pytest

from usdretime.devices.isdv4 import Isdv4Parser, Isdv4Query, encode_pen, encode_query
from usdretime.devices.samples import BUTTON_ERASER, BUTTON_SIDE, BUTTON_SIDE2
from usdretime.devices.summa import SummaParser, encode_config
from usdretime.devices.summa import encode_packet as summa_packet
from usdretime.devices.wacom4 import Wacom4Parser, encode_packet, model_from_response

# wacom_w8001.c, parse_pen_data():
#   coord->rdy = data[0] & 0x20;  coord->tsw = data[0] & 0x01;
#   coord->f1 = data[0] & 0x02;   coord->f2 = data[0] & 0x04;
#   coord->x = (data[1] & 0x7F) << 9;  coord->x |= (data[2] & 0x7F) << 2;  coord->x |= (data[6] & 0x60) >> 5;
#   coord->y = (data[3] & 0x7F) << 9;  coord->y |= (data[4] & 0x7F) << 2;  coord->y |= (data[6] & 0x18) >> 3;
#   coord->pen_pressure = data[5] & 0x7F;  coord->pen_pressure |= (data[6] & 0x07) << 7;
#   coord->tilt_x = data[7] & 0x7F;  coord->tilt_y = data[8] & 0x7F;
# x = 12345 = 24<<9 | 14<<2 | 1, y = 6789 = 13<<9 | 33<<2 | 1, pressure = 600 = 4<<7 | 88, tip + in range:
ISDV4_PEN = bytes([0xA1, 0x18, 0x0E, 0x0D, 0x21, 0x58, 0x2C, 0x46, 0x32])

# isdv4.h, isdv4ParseQuery():
#   reply->x_max = (buffer[1] << 9) | (buffer[2] << 2) | ((buffer[6] >> 5) & 0x3);
#   reply->y_max = (buffer[3] << 9) | (buffer[4] << 2) | ((buffer[6] >> 3) & 0x3);
#   reply->pressure_max = (buffer[6] & 0x7) << 7 | buffer[5];
#   reply->tilt_y_max = buffer[7];  reply->tilt_x_max = buffer[8];  reply->version = buffer[9] << 7 | buffer[10];
# a ThinkPad X201's 26312 x 16520, pressure 255, version 515 = 4<<7 | 3:
ISDV4_QUERY = bytes([0xC0, 0x33, 0x32, 0x20, 0x22, 0x7F, 0x01, 0x00, 0x00, 0x04, 0x03])

# wacom_serial4.c, wacom_handle_packet():
#   in_proximity_p = data[0] & 0x40;  stylus_p = data[0] & 0x20;  button = (data[3] & 0x78) >> 3;
#   x = (data[0] & 3) << 14 | data[1]<<7 | data[2];  y = (data[3] & 3) << 14 | data[4]<<7 | data[5];
#   z = data[6] & 0x7f;  if (extra_z_bits >= 1) z = z << 1 | (data[3] & 0x4) >> 2;  z = z ^ (0x40 << extra_z_bits);
# x = 5000 = 39<<7 | 8, y = 3000 = 23<<7 | 56, tip (button 1), z = ((0x24 << 1) | 0) ^ 0x80 = 200:
WACOM4_PEN = bytes([0xE8, 0x27, 0x08, 0x08, 0x17, 0x38, 0x24])

# xf86Summa.c, xf86SumReadInput(), "Format of 5 bytes data packet for SummaSketch Tablets":
#   Byte 1  bit 7 Phasing bit always 1, bit 6 Proximity bit, bit 5 Tablet ID, bit 4 X sign,
#           bit 3 Y sign (always 1 in absolute mode), bit 2-0 Button status
#   Byte 2  bit 7 Always 0, bits 6-0 = X6 - X0      Byte 3  bit 7 Always 0, bits 6-0 = X13 - X7
#   Byte 4  bit 7 Always 0, bits 6-0 = Y6 - Y0      Byte 5  bit 7 Always 0, bits 6-0 = Y13 - Y7
#   prox = (priv->sumData[0] & PROXIMITY_BIT)? 0: 1;   buttons = (priv->sumData[0] & BUTTON_BITS);
#   x = (int)priv->sumData[1] + ((int)priv->sumData[2] << 7);  y = (int)priv->sumData[3] + ((int)priv->sumData[4] << 7);
# x = 5000 = 39<<7 | 8, y = 3000 = 23<<7 | 56, in proximity (bit 6 clear), both sign bits, button 1 (the tip):
# 0x80 | 0x10 | 0x08 | 1. gpm's R_summa writes the same bytes for the left button: buffer[0]=0x98+1,
# buffer[1]=x & 0x7f, buffer[2]=(x >> 7) & 0x7f, buffer[3]=y & 0x7f, buffer[4]=(y >> 7) & 0x7f.
SUMMA_PEN = bytes([0x99, 0x08, 0x27, 0x38, 0x17])
SUMMA_OUT_OF_RANGE = bytes([0xD8, 0x08, 0x27, 0x38, 0x17])  # bit 6 set: prox = 0

# xf86SumOpen(), the answer to the resolution letter + "a":
#   priv->sumMaxX = (buffer[1] & 0x7f) | (buffer[2] << 7);  priv->sumMaxY = (buffer[3] & 0x7f) | (buffer[4] << 7);
# an 18 x 12 inch tablet at 500 lpi: 9000 = 70<<7 | 40, 6000 = 46<<7 | 112:
SUMMA_CONFIG = bytes([0x98, 0x28, 0x46, 0x70, 0x2E])


def test_isdv4_pen_packet_decodes_the_kernels_layout() -> None:
    p = Isdv4Parser()
    [s] = p.feed(ISDV4_PEN, t=1.5)
    assert (s.t, s.x, s.y) == (1.5, 12345.0, float(0xFFFF - 6789))
    assert s.pressure == pytest.approx(600 / 1023)
    assert s.down and s.proximity and s.buttons == 0 and s.source == "isdv4"
    assert p.skipped == 0 and p.packets == 1


def test_isdv4_encoder_writes_the_golden_packet() -> None:
    assert encode_pen(12345, 6789, 600, tip=True, tilt_x=0x46, tilt_y=0x32) == ISDV4_PEN


def test_isdv4_query_reply_sets_ranges_and_flips_y() -> None:
    p = Isdv4Parser()
    assert p.feed(ISDV4_QUERY) == []
    assert p.query == Isdv4Query(26312, 16520, 255, 0, 0, 515)
    assert encode_query(p.query) == ISDV4_QUERY
    [s] = p.feed(encode_pen(100, 16520, 255, tip=True))
    assert (s.x, s.y, s.pressure) == (100.0, 0.0, 1.0)


def test_isdv4_side_switch_and_eraser_bits() -> None:
    [s] = Isdv4Parser().feed(bytes([0x80 | 0x20 | 0x04 | 0x02]) + ISDV4_PEN[1:])
    assert s.buttons == BUTTON_SIDE | BUTTON_ERASER and not s.down


def test_isdv4_resync_skips_to_the_next_header_and_counts() -> None:
    p = Isdv4Parser()
    garbage = bytes([0x01, 0x7F, 0xA1, 0x05])  # stray bytes, then a header cut short by the next one
    samples = p.feed(garbage + ISDV4_PEN)
    assert len(samples) == 1 and samples[0].x == 12345.0
    assert p.skipped == 4


def test_isdv4_out_of_range_packet_is_garbage_after_query() -> None:
    p = Isdv4Parser()
    p.feed(ISDV4_QUERY)
    assert p.feed(encode_pen(30000, 100, 10, tip=True)) == []  # x beyond 26312
    assert p.skipped == 9


def test_wacom4_packet_decodes_the_kernels_layout() -> None:
    p = Wacom4Parser()
    [s] = p.feed(WACOM4_PEN, t=2.0)
    assert (s.t, s.x, s.y) == (2.0, 5000.0, float(0xFFFF - 3000))
    assert s.pressure == pytest.approx(200 / 255)
    assert s.down and s.proximity and s.source == "wacom4"


def test_wacom4_encoder_writes_the_golden_packet() -> None:
    assert encode_packet(5000, 3000, 200, tip=True) == WACOM4_PEN


def test_wacom4_answers_set_model_pressure_bits_and_max() -> None:
    p = Wacom4Parser()
    assert p.feed(b"~#ET-0405-R,V1.1\r~C5103,3711\r") == []
    assert p.model is not None and p.model.code == "ET" and p.model.version == (1, 1)
    assert p.extra_z_bits == 2 and p.max_pressure == 511  # wacom_serial4.c: MODEL_GRAPHIRE extra_z_bits = 2
    assert (p.max_x, p.max_y) == (5103, 3711)
    [s] = p.feed(encode_packet(5103, 0, 511, tip=True, extra_z_bits=2))
    assert (s.x, s.y, s.pressure) == (5103.0, 3711.0, 1.0)


def test_wacom4_digitizer_ii_old_rom_has_no_extra_pressure_bits() -> None:
    assert model_from_response(b"~#UD-1212-R,V1.2").extra_z_bits == 0
    assert model_from_response(b"~#UD-1212-R,V1.4").extra_z_bits == 1


def test_wacom4_penpartner_answer_without_cr_is_flushed() -> None:
    p = Wacom4Parser()
    p.feed(b"~#CT-0045R,V1.3")
    assert p.model is None
    assert p.flush_response() == b"~#CT-0045R,V1.3"
    assert p.model is not None and p.model.name == "Wacom PenPartner"


def test_wacom4_resync_counts_skipped_bytes() -> None:
    p = Wacom4Parser()
    samples = p.feed(b"\x01\x02" + WACOM4_PEN[:4] + WACOM4_PEN)
    assert len(samples) == 1 and p.skipped == 6


def test_summa_packet_decodes_xf86summas_layout() -> None:
    p = SummaParser()
    [s] = p.feed(SUMMA_PEN, t=2.0)
    assert (s.t, s.x, s.y) == (2.0, 5000.0, float(0x3FFF - 3000))
    assert s.down and s.proximity and s.buttons == 0 and s.source == "summa"
    assert s.pressure == 1.0  # the MM format has no pressure: full while the tip is down
    assert p.skipped == 0 and p.packets == 1


def test_summa_encoder_writes_the_golden_packets() -> None:
    assert summa_packet(5000, 3000, tip=True) == SUMMA_PEN
    assert summa_packet(5000, 3000, proximity=False) == SUMMA_OUT_OF_RANGE
    assert encode_config(9000, 6000) == SUMMA_CONFIG


def test_summa_proximity_bit_set_means_out_of_range() -> None:
    [s] = SummaParser().feed(SUMMA_OUT_OF_RANGE)
    assert not s.proximity and not s.down and s.pressure == 0.0


def test_summa_button_bits_above_the_tip_are_side_switches() -> None:
    p = SummaParser()
    side, side2 = p.feed(bytes([0x9A]) + SUMMA_PEN[1:] + bytes([0x9C]) + SUMMA_PEN[1:])
    assert (side.down, side.buttons) == (False, BUTTON_SIDE)
    assert (side2.down, side2.buttons) == (False, BUTTON_SIDE2)


def test_summa_config_answer_sets_the_maxima_and_flips_y() -> None:
    p = SummaParser()
    p.expect_config()
    assert p.feed(SUMMA_CONFIG[:2]) == [] and p.feed(SUMMA_CONFIG[2:]) == []  # not a pen sample
    assert p.config == (9000, 6000) and (p.max_x, p.max_y) == (9000, 6000)
    [s] = p.feed(summa_packet(9000, 0, tip=True))
    assert (s.x, s.y) == (9000.0, 6000.0)


def test_summa_firmware_id_is_read_up_to_cr() -> None:
    p = SummaParser()
    p.expect_firmware_id()
    assert p.feed(b"SUMMA MM") == [] and p.firmware is None
    assert p.feed(b"1201 V2\r" + SUMMA_PEN) != []
    assert p.firmware == "SUMMA MM1201 V2" and p.skipped == 0


def test_summa_resync_skips_to_the_next_header_and_counts() -> None:
    p = SummaParser()
    samples = p.feed(b"\x01\x7f" + SUMMA_PEN[:3] + SUMMA_PEN)  # stray bytes, a packet cut short
    assert len(samples) == 1 and samples[0].x == 5000.0
    assert p.skipped == 5


def test_summa_out_of_range_packet_is_garbage_after_config() -> None:
    p = SummaParser()
    p.expect_config()
    p.feed(SUMMA_CONFIG)
    assert p.feed(summa_packet(9001, 100, tip=True)) == []  # x beyond 9000
    assert p.skipped == 5

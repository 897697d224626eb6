#!/usr/bin/env python3
"""An X window dump (XWD, as Xvfb -fbdir keeps its screen) to PNG; prints its size and how
many colours a sample of it holds. usage: xwd_to_png.py screen.xwd out.png"""
import struct
import sys
import zlib

data = open(sys.argv[1], 'rb').read()
(header_size, version, _fmt, _depth, width, height, _xoff, byte_order, _unit, _bit_order, _pad,
 bits_per_pixel, bytes_per_line, _visual, red_mask, green_mask, blue_mask, _bits_rgb, _cmap,
 ncolors) = struct.unpack('>20I', data[:80])
assert version == 7 and bits_per_pixel == 32, f'not a 32-bit XWD (version {version}, {bits_per_pixel} bpp)'
pixels = data[header_size + 12 * ncolors:]


def shift(mask):
    return (mask & -mask).bit_length() - 1


order = '<' if byte_order == 0 else '>'
rows, colours = [], set()
for y in range(height):
    line = pixels[y * bytes_per_line:y * bytes_per_line + 4 * width]
    values = struct.unpack(f'{order}{width}I', line)
    row = bytearray(b'\0')  # PNG filter: none
    for v in values:
        row += bytes(((v & red_mask) >> shift(red_mask), (v & green_mask) >> shift(green_mask),
                      (v & blue_mask) >> shift(blue_mask)))
    colours.update(values[::97])
    rows.append(bytes(row))


def chunk(kind, body):
    return struct.pack('>I', len(body)) + kind + body + struct.pack('>I', zlib.crc32(kind + body) & 0xffffffff)


png = (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', width, height, 8, 2, 0, 0, 0)) +
       chunk(b'IDAT', zlib.compress(b''.join(rows), 6)) + chunk(b'IEND', b''))
open(sys.argv[2], 'wb').write(png)
print(f'{width}x{height} {len(colours)}')

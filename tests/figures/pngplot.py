"""A bifurcation diagram as a small grayscale PNG, with the standard library only (zlib).

Top panel: beta on the section (wrapped, -pi .. pi) against gamma; bottom strip: the
largest Lyapunov exponent per gamma, with a dashed zero line. No text is drawn: the
axes' ranges are stated in the report next to the image.
"""
import struct
import zlib

W, H_TOP, H_GAP, H_BOT = 900, 420, 12, 140
H = H_TOP + H_GAP + H_BOT
PI = 3.141592653589793


def _png(path, pix, w, h):
    raw = b"".join(b"\x00" + bytes(pix[y * w:(y + 1) * w]) for y in range(h))

    def chunk(tag, data):
        c = struct.pack(">I", len(data)) + tag + data
        return c + struct.pack(">I", zlib.crc32(tag + data) & 0xffffffff)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 9)))
        f.write(chunk(b"IEND", b""))


def bifurcation_png(path, points, lyap, grange, lrange=(-0.1, 0.05)):
    """points: (gamma, beta) pairs; lyap: (gamma, lambda or None) pairs."""
    pix = bytearray([255]) * (W * H)
    g0, g1 = grange

    def gx(g):
        return int(round((g - g0) / (g1 - g0) * (W - 1)))

    # frames and grid lines every 0.1 in gamma, beta = 0 and +-pi/2 in the top panel
    for x in range(W):
        for y in (0, H_TOP - 1, H_TOP + H_GAP, H - 1):
            pix[y * W + x] = 0
    for y in list(range(0, H_TOP)) + list(range(H_TOP + H_GAP, H)):
        pix[y * W] = 0
        pix[y * W + W - 1] = 0
    k = 1
    while g0 + 0.1 * k < g1 - 1e-9:
        x = gx(g0 + 0.1 * k)
        for y in list(range(0, H_TOP, 3)) + list(range(H_TOP + H_GAP, H, 3)):
            pix[y * W + x] = 190
        k += 1
    for b in (-PI / 2, 0.0, PI / 2):
        y = int(round((PI - b) / (2 * PI) * (H_TOP - 1)))
        for x in range(0, W, 3):
            pix[y * W + x] = 190
    for g, b in points:
        x = gx(g)
        y = int(round((PI - b) / (2 * PI) * (H_TOP - 1)))
        if 0 <= x < W and 0 <= y < H_TOP:
            pix[y * W + x] = 0
    l0, l1 = lrange

    def ly(v):
        v = min(max(v, l0), l1)
        return H_TOP + H_GAP + 1 + int(round((l1 - v) / (l1 - l0) * (H_BOT - 3)))

    yz = ly(0.0)
    for x in range(0, W, 6):
        pix[yz * W + x] = 120
        pix[yz * W + x + 1] = 120
    prev = None
    for g, v in sorted(lyap):
        if v is None:
            prev = None
            continue
        x, y = gx(g), ly(v)
        if prev is not None:
            y0, y1 = sorted((prev[1], y))
            for yy in range(y0, y1 + 1):
                pix[yy * W + x] = 0
        pix[y * W + x] = 0
        prev = (x, y)
    _png(path, pix, W, H)

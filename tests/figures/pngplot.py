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


# Basin maps: an RGB image, a colour per label (0: unknown, white), the attractors'
# points on top as black crosses.
BASIN_COLOURS = [(255, 255, 255), (150, 185, 240), (245, 175, 130), (160, 215, 150),
                 (215, 160, 215), (225, 215, 120), (140, 210, 210), (200, 200, 200)]


def _png_rgb(path, pix, w, h):
    raw = b"".join(b"\x00" + bytes(pix[3 * y * w:3 * (y + 1) * w]) for y in range(h))

    def chunk(tag, data):
        c = struct.pack(">I", len(data)) + tag + data
        return c + struct.pack(">I", zlib.crc32(tag + data) & 0xffffffff)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 9)))
        f.write(chunk(b"IEND", b""))


def basin_png(path, labels, nb, nd, brange, drange, points, scale=4):
    """labels: nb * nd bytes (beta slowest, beta_dot fastest; 0 unknown, k attractor k);
    beta left to right over brange, beta_dot bottom to top over drange; points: (beta,
    beta_dot) of the attractors, drawn where they fall inside the window."""
    w, h = nb * scale, nd * scale
    pix = bytearray(3 * w * h)
    for j in range(nb):
        for k in range(nd):
            c = BASIN_COLOURS[min(labels[j * nd + k], len(BASIN_COLOURS) - 1)]
            for yy in range((nd - 1 - k) * scale, (nd - k) * scale):
                for xx in range(j * scale, (j + 1) * scale):
                    o = 3 * (yy * w + xx)
                    pix[o:o + 3] = bytes(c)
    b0, b1 = brange
    d0, d1 = drange
    for b, d in points:
        if not (b0 <= b <= b1 and d0 <= d <= d1):
            continue
        x = int(round((b - b0) / (b1 - b0) * (w - 1)))
        y = int(round((d1 - d) / (d1 - d0) * (h - 1)))
        for t in range(-4, 5):
            for xx, yy in ((x + t, y), (x, y + t)):
                if 0 <= xx < w and 0 <= yy < h:
                    o = 3 * (yy * w + xx)
                    pix[o:o + 3] = b"\x00\x00\x00"
    _png_rgb(path, pix, w, h)

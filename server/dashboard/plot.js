/*
 * plot.js: the dashboard's plots, drawn on one canvas each with no library.
 *
 * A plot holds series of two kinds: "line" (a polyline through x[i], y[i]; NaN breaks
 * it) and "points" (squares of `size` pixels). Points are drawn as one batched path per
 * series, so a bifurcation diagram of tens of thousands of points costs one fill; lines
 * are thinned to at most two vertices per pixel column (min and max) before stroking.
 *
 * A series may also be "errors" (a vertical bar y +- e[i] at each x[i]) or "marks"
 * (labelled markers: text[i] above a diamond at x[i], y[i]; labels that would overlap are
 * stacked). Lines take a dash pattern (`dash`, in pixels); points take one colour per
 * point through `cls` (an index per point into `palette`), drawn as one path per colour;
 * `legendItems` [{name, color, dash}] adds legend entries (the palette's meaning).
 *
 * Interaction: drag a rectangle to zoom (a drag that is mostly horizontal zooms x only),
 * the wheel zooms around the cursor, double-click restores the full view; hovering shows
 * the nearest point of any series (a per-series grid of screen cells makes that fast); a
 * click (no drag) calls opts.onPick(x, y, plot) when given (the diagrams' "simulate
 * here"). The y axis' label sits left of the widest tick label, so they never overlap.
 *
 * Exports: PNG at twice the screen's pixels with the legend and opts.caption (lines of
 * parameters and units) drawn into the picture, SVG (the same drawing through a small
 * canvas-to-SVG context, so the vector file is what the screen shows), and CSV of the
 * data behind the plot (opts.csv, or every series' x and y).
 *
 * Axes may be logarithmic (logY, logX, or switched by the "log x" / "log y" boxes when
 * opts.logToggle): values <= 0 are then not drawn.
 */
(function (global) {
	"use strict";

	const PAD = { left: 64, right: 14, top: 26, bottom: 40 };
	const FONT = "12px system-ui, sans-serif";

	/* "Nice" tick values covering [lo, hi], about n of them. */
	function ticksLinear(lo, hi, n) {
		const span = hi - lo;
		if (!(span > 0) || !isFinite(span))
			return [lo];
		const raw = span / n, mag = Math.pow(10, Math.floor(Math.log10(raw)));
		const r = raw / mag, step = (r < 1.5 ? 1 : r < 3.5 ? 2 : r < 7.5 ? 5 : 10) * mag;
		const out = [];
		for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step)
			out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
		return out;
	}

	/* Powers of ten (and 2, 5 between them when few decades) covering [lo, hi] (> 0). */
	function ticksLog(lo, hi) {
		const a = Math.floor(Math.log10(lo)), b = Math.ceil(Math.log10(hi));
		const every = Math.max(1, Math.ceil((b - a) / 8)), out = [];
		for (let e = a; e <= b; e += every) {
			const v = Math.pow(10, e);
			if (v >= lo && v <= hi)
				out.push(v);
			if (b - a <= 3)
				for (const m of [2, 5])
					if (v * m >= lo && v * m <= hi)
						out.push(v * m);
		}
		/* within a decade, with fewer than two of 1, 2, 5 in it: linear ticks, so the
		 * axis has labels to read it by */
		return out.length >= 2 ? out.sort((p, q) => p - q) : ticksLinear(lo, hi, 4);
	}

	function fmt(v) {
		if (v === 0)
			return "0";
		const a = Math.abs(v);
		if (a >= 1e5 || a < 1e-3)      /* 1e-4, 2.5e-6, 1.23e7: no trailing zeros */
			return v.toExponential(2).replace("e+", "e").replace(/\.?0+e/, "e");
		return String(Number(v.toPrecision(5)));
	}

	/* The swatch of a legend entry (HTML). */
	function swatch(it) {
		const sw = document.createElement("i");
		if (it.dash && it.dash.length)
			sw.style.background = "repeating-linear-gradient(90deg," + it.color + " 0 3px,transparent 3px 6px)";
		else
			sw.style.background = it.color;
		return sw;
	}

	/* Room left and right of a title line, px. */
	const TITLE_MARGIN = 4;

	/* A title laid out for a plot w px wide: at 12 px bold on one line when it fits, else
	 * wrapped at spaces onto two lines, else at 11 and then 10 px on as many lines as it
	 * takes (a word wider than the plot is cut into pieces that fit). {lines, font, lh}. */
	function titleLayout(g, title, w) {
		const max = Math.max(40, w - 2 * TITLE_MARGIN);
		let best = null;
		for (const px of [12, 11, 10]) {
			const font = "600 " + px + "px system-ui, sans-serif";
			g.font = font;
			const lines = wrapText(g, String(title || ""), max);
			best = { lines, font, lh: px + 3 };
			if (lines.length <= (px === 12 ? 2 : 3)) break;
		}
		return best;
	}

	/* text broken into lines no wider than max px at g's font: at spaces, and inside a
	 * word only when the word alone is wider. */
	function wrapText(g, text, max) {
		const out = [];
		let line = "";
		for (let word of text.split(/\s+/).filter((x) => x !== "")) {
			const joined = line ? line + " " + word : word;
			if (g.measureText(joined).width <= max) { line = joined; continue; }
			if (line) out.push(line);
			line = "";
			while (g.measureText(word).width > max) {
				let k = word.length - 1;
				while (k > 1 && g.measureText(word.slice(0, k)).width > max) k--;
				out.push(word.slice(0, k));
				word = word.slice(k);
			}
			line = word;
		}
		if (line || out.length === 0) out.push(line);
		return out;
	}

	class Plot {
		/* el: the element to fill; opts: {title, xlabel, ylabel, logX, logY, logToggle,
		 * caption (string, array or function giving the lines printed under an export),
		 * onPick (x, y, plot), file, csv} */
		constructor(el, opts) {
			this.opts = Object.assign({ title: "", xlabel: "x", ylabel: "y" }, opts || {});
			this.series = [];
			this.view = null;          /* {x0, x1, y0, y1} in data units, null: all */
			this.root = document.createElement("div");
			this.root.className = "plot";
			this.canvas = document.createElement("canvas");
			this.canvas.className = "plot-canvas";
			this.tip = document.createElement("div");
			this.tip.className = "plot-tip";
			this.tip.hidden = true;
			this.pick = document.createElement("div");
			this.pick.className = "plot-pick";
			this.pick.hidden = true;
			const bar = document.createElement("div");
			bar.className = "plot-bar";
			if (this.opts.logToggle) {
				for (const ax of ["X", "Y"]) {
					const l = document.createElement("label");
					l.className = "inline";
					const cb = document.createElement("input");
					cb.type = "checkbox";
					cb.checked = !!this.opts["log" + ax];
					cb.dataset.log = ax.toLowerCase();
					cb.addEventListener("change", () => this.setLog(ax, cb.checked));
					l.append(cb, " log " + ax.toLowerCase());
					bar.append(l);
				}
			}
			bar.append(this.button("Reset zoom", () => this.reset()),
				this.button("PNG", () => this.exportPNG()),
				this.button("SVG", () => this.exportSVG()),
				this.button("CSV", () => this.exportCSV()));
			this.legend = document.createElement("span");
			this.legend.className = "plot-legend";
			bar.prepend(this.legend);
			this.root.append(bar, this.canvas, this.tip, this.pick);
			el.append(this.root);
			this.bind();
			this.resizeObserver = new ResizeObserver(() => this.draw());
			this.resizeObserver.observe(this.canvas);
		}

		button(label, fn) {
			const b = document.createElement("button");
			b.type = "button";
			b.textContent = label;
			b.className = "small";
			b.addEventListener("click", fn);
			return b;
		}

		/* s: {name, kind: "line"|"points"|"errors"|"marks", x, y, e, text, color, size,
		 * width, dash, cls, palette, legendItems} */
		add(s) {
			this.series.push(Object.assign({ kind: "line", color: "#1f6feb", size: 2, width: 1.25 }, s));
			this.changed();
			return this;
		}

		/* Drop every series (a diagram redrawn as it grows keeps its view). */
		clear() {
			this.series = [];
			this.changed();
			return this;
		}

		changed() {
			this.grids = null;
			this.cached = null;
			this.updateLegend();
		}

		setLog(ax, on) {
			this.opts["log" + ax] = on;
			this.view = null;
			this.cached = null;
			this.draw();
		}

		/* The legend's entries: each named series, then each series' legendItems. */
		legendEntries() {
			const out = [];
			for (const s of this.series) {
				if (s.name) out.push({ name: s.name, color: s.color, dash: s.kind === "line" ? s.dash : null });
				for (const it of s.legendItems || []) out.push(it);
			}
			return out;
		}

		updateLegend() {
			this.legend.replaceChildren(...this.legendEntries().map((it) => {
				const item = document.createElement("span");
				item.append(swatch(it), document.createTextNode(it.name));
				return item;
			}));
		}

		/* The data bounds over all series (positive values only on log axes), cached. */
		bounds() {
			if (!this.cached)
				this.cached = this.scanBounds();
			return this.cached;
		}

		scanBounds() {
			let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
			const lx = this.opts.logX, ly = this.opts.logY;
			for (const s of this.series) {
				if (s.bounds === false) continue;
				for (let i = 0; i < s.x.length; i++) {
					const x = s.x[i], e = s.kind === "errors" ? Math.abs(s.e[i]) || 0 : 0;
					for (const y of e ? [s.y[i] - e, s.y[i] + e] : [s.y[i]]) {
						if (!isFinite(x) || !isFinite(y) || (lx && x <= 0) || (ly && y <= 0))
							continue;
						if (x < x0) x0 = x;
						if (x > x1) x1 = x;
						if (y < y0) y0 = y;
						if (y > y1) y1 = y;
					}
				}
			}
			if (x0 > x1)
				return { x0: lx ? 0.1 : 0, x1: 1, y0: ly ? 0.1 : 0, y1: 1 };
			/* opts.xRange: the x extent to show whatever the data (a sweep drawn as it
			 * grows keeps its whole range) */
			if (Array.isArray(this.opts.xRange) && this.opts.xRange[0] < this.opts.xRange[1])
				[x0, x1] = [Math.min(x0, this.opts.xRange[0]), Math.max(x1, this.opts.xRange[1])];
			/* a range within rounding of one value (a constant torque's effort per
			 * period) is that value: drawn flat, not its last bits magnified */
			const grow = (a, b, log) => {
				const flat = b - a <= 1e-9 * Math.max(Math.abs(a), Math.abs(b));
				if (log)
					return flat ? [a / 2, b * 2] : [a / Math.pow(b / a, 0.03), b * Math.pow(b / a, 0.03)];
				const d = flat ? (Math.abs(a) || 1) * 0.05 : (b - a) * 0.03;
				return [a - d, b + d];
			};
			[x0, x1] = grow(x0, x1, lx);
			[y0, y1] = grow(y0, y1, ly);
			return { x0, x1, y0, y1 };
		}

		/* The y ticks of a view on a plot area of height hPx (depends on no width). */
		yTicks(v, hPx) {
			return this.opts.logY ? ticksLog(v.y0, v.y1) : ticksLinear(v.y0, v.y1, Math.max(2, hPx / 50));
		}

		/* Data -> pixel transforms for the current view and size. The left margin holds
		 * the widest y tick label and the rotated y label beside it. */
		frame() {
			const v = this.view || this.bounds();
			const w = this.cssW, h = this.cssH;
			const g = this.measure || (this.measure = document.createElement("canvas").getContext("2d"));
			const title = titleLayout(g, this.opts.title, w);
			const T = PAD.top + (title.lines.length > 1 ? (title.lines.length - 1) * title.lh : 0), B = h - PAD.bottom;
			const yt = this.yTicks(v, B - T);
			g.font = FONT;
			let tw = 0;
			for (const t of yt) tw = Math.max(tw, g.measureText(fmt(t)).width);
			const L = Math.max(PAD.left, Math.ceil(tw) + 5 + 24), R = w - PAD.right;
			const f = (log) => log ? Math.log10 : (t) => t;
			const fx = f(this.opts.logX), fy = f(this.opts.logY);
			const ax = fx(v.x0), bx = fx(v.x1), ay = fy(v.y0), by = fy(v.y1);
			const sx = (R - L) / (bx - ax), sy = (B - T) / (by - ay);
			return {
				v, L, R, T, B, yt, tw, title,
				px: (x) => L + (fx(x) - ax) * sx,
				py: (y) => B - (fy(y) - ay) * sy,
				dx: (p) => { const t = ax + (p - L) / sx; return this.opts.logX ? Math.pow(10, t) : t; },
				dy: (p) => { const t = ay + (B - p) / sy; return this.opts.logY ? Math.pow(10, t) : t; },
			};
		}

		draw() {
			const c = this.canvas, dpr = window.devicePixelRatio || 1;
			const w = c.clientWidth, h = c.clientHeight;
			if (w === 0 || h === 0)
				return;
			if (c.width !== Math.round(w * dpr) || c.height !== Math.round(h * dpr)) {
				c.width = Math.round(w * dpr);
				c.height = Math.round(h * dpr);
			}
			this.cssW = w;
			this.cssH = h;
			this.grids = null;
			const g = c.getContext("2d");
			g.setTransform(dpr, 0, 0, dpr, 0, 0);
			this.render(g, w, h);
			if (this.drag)
				this.drawDrag(g, this.frame());
		}

		/* The whole plot into context g of w x h CSS pixels (a canvas or the SVG context). */
		render(g, w, h) {
			g.fillStyle = "#fff";
			g.fillRect(0, 0, w, h);
			const F = this.frame();
			this.drawAxes(g, F);
			g.save();
			g.beginPath();
			g.rect(F.L, F.T, F.R - F.L, F.B - F.T);
			g.clip();
			for (const s of this.series) {
				const fn = s.kind === "points" ? this.drawPoints : s.kind === "errors" ? this.drawErrors :
					s.kind === "marks" ? this.drawMarks : this.drawLine;
				fn.call(this, g, F, s);
			}
			g.restore();
			return F;
		}

		drawAxes(g, F) {
			const o = this.opts, v = F.v;
			g.font = FONT;
			g.strokeStyle = "#d8dee4";
			g.fillStyle = "#57606a";
			g.lineWidth = 1;
			g.setLineDash([]);
			const xt = o.logX ? ticksLog(v.x0, v.x1) : ticksLinear(v.x0, v.x1, Math.max(2, (F.R - F.L) / 90));
			g.textAlign = "center";
			g.textBaseline = "top";
			for (const t of xt) {
				const x = Math.round(F.px(t)) + 0.5;
				g.beginPath(); g.moveTo(x, F.T); g.lineTo(x, F.B); g.stroke();
				g.fillText(fmt(t), x, F.B + 4);
			}
			g.textAlign = "right";
			g.textBaseline = "middle";
			for (const t of F.yt) {
				const y = Math.round(F.py(t)) + 0.5;
				g.beginPath(); g.moveTo(F.L, y); g.lineTo(F.R, y); g.stroke();
				g.fillText(fmt(t), F.L - 5, y);
			}
			g.strokeStyle = "#8c959f";
			g.strokeRect(F.L + 0.5, F.T + 0.5, F.R - F.L, F.B - F.T);
			g.fillStyle = "#24292f";
			g.textAlign = "center";
			g.textBaseline = "bottom";
			g.fillText(o.xlabel, (F.L + F.R) / 2, this.cssH - 4);
			/* the title over the plot area, wrapped or shrunk to the width (titleLayout),
			 * each line kept inside the picture */
			g.font = F.title.font;
			g.textBaseline = "top";
			this.titleBoxes = [];
			F.title.lines.forEach((line, i) => {
				const lw = g.measureText(line).width;
				const x = Math.max(lw / 2 + TITLE_MARGIN, Math.min(this.cssW - lw / 2 - TITLE_MARGIN, (F.L + F.R) / 2));
				g.fillText(line, x, 6 + i * F.title.lh);
				this.titleBoxes.push({ text: line, x0: x - lw / 2, x1: x + lw / 2, y: 6 + i * F.title.lh });
			});
			g.font = FONT;
			g.save();
			/* the label's centre line: left of the widest tick label by 5 px and half a line */
			g.translate(Math.max(10, F.L - 5 - F.tw - 10), (F.T + F.B) / 2);
			g.rotate(-Math.PI / 2);
			g.textBaseline = "middle";
			g.fillText(o.ylabel, 0, 0);
			g.restore();
		}

		visible(x, y) {
			return isFinite(x) && isFinite(y) && !(this.opts.logX && x <= 0) && !(this.opts.logY && y <= 0);
		}

		drawPoints(g, F, s) {
			const n = s.x.length, sz = s.size, h = sz / 2;
			const groups = s.cls && s.palette ? s.palette.map((c, k) => [c, k]) : [[s.color, -1]];
			for (const [color, k] of groups) {
				g.fillStyle = color;
				g.beginPath();
				for (let i = 0; i < n; i++) {
					if (k >= 0 && s.cls[i] !== k) continue;
					const x = s.x[i], y = s.y[i];
					if (!this.visible(x, y)) continue;
					g.rect(F.px(x) - h, F.py(y) - h, sz, sz);
				}
				g.fill();
			}
		}

		/* y +- e as vertical bars with caps. */
		drawErrors(g, F, s) {
			g.strokeStyle = s.color;
			g.lineWidth = s.width || 1;
			g.setLineDash([]);
			g.beginPath();
			for (let i = 0; i < s.x.length; i++) {
				const x = s.x[i], y = s.y[i], e = Math.abs(s.e[i]);
				if (!this.visible(x, y) || !isFinite(e)) continue;
				const X = F.px(x), lo = this.opts.logY && y - e <= 0 ? F.B : F.py(y - e), hi = F.py(y + e);
				g.moveTo(X, lo); g.lineTo(X, hi);
				g.moveTo(X - 2, lo); g.lineTo(X + 2, lo);
				g.moveTo(X - 2, hi); g.lineTo(X + 2, hi);
			}
			g.stroke();
		}

		/* Labelled markers. A label goes above its marker, or higher, or below it: the
		 * first place where its box overlaps no label placed before (left to right), kept
		 * inside the plot area. */
		drawMarks(g, F, s) {
			const idx = [];
			for (let i = 0; i < s.x.length; i++) if (this.visible(s.x[i], s.y[i])) idx.push(i);
			idx.sort((a, b) => F.px(s.x[a]) - F.px(s.x[b]));
			g.font = FONT;
			const boxes = [];
			const free = (b) => boxes.every((o) => b.x1 < o.x0 || b.x0 > o.x1 || b.y1 < o.y0 || b.y0 > o.y1);
			for (const i of idx) {
				const X = F.px(s.x[i]), Y = F.py(s.y[i]), r = s.size || 4;
				g.fillStyle = s.color;
				g.strokeStyle = "#fff";
				g.lineWidth = 1;
				g.setLineDash([]);
				g.beginPath();
				if (s.shape === "circle") {
					/* the paper's "o": a hollow circle (a 16-gon, which the SVG context draws too) */
					for (let k = 0; k <= 16; k++) {
						const a = 2 * Math.PI * k / 16;
						if (k === 0) g.moveTo(X + r, Y); else g.lineTo(X + r * Math.cos(a), Y + r * Math.sin(a));
					}
					g.strokeStyle = s.color;
					g.stroke();
				} else {
					g.moveTo(X, Y - r); g.lineTo(X + r, Y); g.lineTo(X, Y + r); g.lineTo(X - r, Y); g.closePath();
					g.fill();
					g.stroke();
				}
				const t = s.text ? s.text[i] : "";
				if (!t) continue;
				const tw = g.measureText(t).width;
				const cx = Math.max(F.L + tw / 2 + 3, Math.min(F.R - tw / 2 - 3, X));
				let box = null;
				for (const dy of [-(r + 3), -(r + 17), -(r + 31), r + 15, r + 29, r + 43]) {
					const base = Math.max(F.T + 13, Math.min(F.B - 2, Y + dy));
					const b = { x0: cx - tw / 2 - 2, x1: cx + tw / 2 + 2, y0: base - 12, y1: base + 1, base };
					if (free(b)) { box = b; break; }
					if (!box) box = b;
				}
				boxes.push(box);
				g.fillStyle = "rgba(255,255,255,0.85)";
				g.fillRect(box.x0, box.y0, box.x1 - box.x0, box.y1 - box.y0);
				g.fillStyle = s.textColor || s.color;
				g.textAlign = "center";
				g.textBaseline = "bottom";
				g.fillText(t, cx, box.base);
			}
		}

		/* A polyline, thinned to the min and max of each pixel column when dense. */
		drawLine(g, F, s) {
			const n = s.x.length;
			g.strokeStyle = s.color;
			g.lineWidth = s.width;
			g.lineJoin = "round";
			g.setLineDash(s.dash || []);
			g.beginPath();
			let pen = false, col = NaN, lo = 0, hi = 0, last = 0;
			const flush = () => {
				if (!isNaN(col)) {
					g.lineTo(col, lo);
					if (hi !== lo) g.lineTo(col, hi);
					g.lineTo(col, last);
				}
			};
			const dense = n > 4 * (F.R - F.L) && s.monotoneX !== false;
			for (let i = 0; i < n; i++) {
				const x = s.x[i], y = s.y[i];
				if (!this.visible(x, y)) {
					if (dense) flush();
					pen = false;
					col = NaN;
					continue;
				}
				const X = F.px(x), Y = F.py(y);
				if (!dense) {
					if (pen) g.lineTo(X, Y); else g.moveTo(X, Y);
					pen = true;
					continue;
				}
				const C = Math.round(X);
				if (!pen) {
					g.moveTo(X, Y);
					pen = true;
					col = C; lo = hi = last = Y;
				} else if (C !== col) {
					flush();
					col = C; lo = hi = last = Y;
				} else {
					if (Y < lo) lo = Y;
					if (Y > hi) hi = Y;
					last = Y;
				}
			}
			if (dense) flush();
			g.stroke();
			g.setLineDash([]);
		}

		drawDrag(g, F) {
			const d = this.drag;
			g.fillStyle = "rgba(31,111,235,0.12)";
			g.strokeStyle = "rgba(31,111,235,0.7)";
			const x = Math.min(d.x0, d.x1), y = d.xOnly ? F.T : Math.min(d.y0, d.y1);
			const w = Math.abs(d.x1 - d.x0), h = d.xOnly ? F.B - F.T : Math.abs(d.y1 - d.y0);
			g.fillRect(x, y, w, h);
			g.strokeRect(x + 0.5, y + 0.5, w, h);
		}

		reset() {
			this.view = null;
			this.draw();
		}

		/* Pixel position of a mouse event on the canvas (CSS pixels). */
		at(e) {
			const r = this.canvas.getBoundingClientRect();
			return [e.clientX - r.left, e.clientY - r.top];
		}

		bind() {
			const c = this.canvas;
			c.addEventListener("mousedown", (e) => {
				if (e.button !== 0) return;
				const [x, y] = this.at(e);
				this.drag = { x0: x, y0: y, x1: x, y1: y };
			});
			window.addEventListener("mousemove", (e) => {
				if (!this.drag) return;
				const [x, y] = this.at(e);
				this.drag.x1 = x;
				this.drag.y1 = y;
				this.drag.xOnly = Math.abs(y - this.drag.y0) < 0.25 * Math.abs(x - this.drag.x0);
				this.draw();
			});
			window.addEventListener("mouseup", () => {
				const d = this.drag;
				if (!d) return;
				this.drag = null;
				if (Math.abs(d.x1 - d.x0) > 4 && (d.xOnly || Math.abs(d.y1 - d.y0) > 4)) {
					const F = this.frame();
					const xs = [F.dx(d.x0), F.dx(d.x1)].sort((a, b) => a - b);
					const ys = d.xOnly ? [F.v.y0, F.v.y1] : [F.dy(d.y0), F.dy(d.y1)].sort((a, b) => a - b);
					this.view = { x0: xs[0], x1: xs[1], y0: ys[0], y1: ys[1] };
				} else if (Math.abs(d.x1 - d.x0) <= 4 && Math.abs(d.y1 - d.y0) <= 4 && this.opts.onPick && this.cssW) {
					const F = this.frame();
					if (d.x0 >= F.L && d.x0 <= F.R && d.y0 >= F.T && d.y0 <= F.B)
						this.opts.onPick(F.dx(d.x0), F.dy(d.y0), this, d.x0, d.y0);
				}
				this.draw();
			});
			c.addEventListener("dblclick", () => { this.pick.hidden = true; this.reset(); });
			c.addEventListener("wheel", (e) => {
				e.preventDefault();
				const F = this.frame(), [px, py] = this.at(e), k = e.deltaY > 0 ? 1.25 : 0.8;
				const zoom = (a, b, p, log) => {
					const m = log ? Math.log10(p) : p, A = log ? Math.log10(a) : a, B = log ? Math.log10(b) : b;
					const na = m + (A - m) * k, nb = m + (B - m) * k;
					return log ? [Math.pow(10, na), Math.pow(10, nb)] : [na, nb];
				};
				const [x0, x1] = zoom(F.v.x0, F.v.x1, F.dx(px), this.opts.logX);
				const [y0, y1] = zoom(F.v.y0, F.v.y1, F.dy(py), this.opts.logY);
				this.view = { x0, x1, y0, y1 };
				this.draw();
			}, { passive: false });
			c.addEventListener("mousemove", (e) => this.hover(e));
			c.addEventListener("mouseleave", () => { this.tip.hidden = true; });
		}

		/* Show el (a bar with text and buttons) where the plot was clicked. */
		showPick(px, py, ...kids) {
			this.pick.replaceChildren(...kids);
			this.pick.hidden = false;
			this.pick.style.left = Math.max(0, Math.min(px - 20, this.cssW - 320)) + "px";
			this.pick.style.top = (py + 34) + "px";
		}

		/* Screen-cell grids of each series for the current frame (built on demand). */
		buildGrids(F) {
			const cell = 16;
			this.grids = this.series.map((s) => {
				const m = new Map();
				if (s.kind === "errors" || s.hover === false) return { cell, m };
				for (let i = 0; i < s.x.length; i++) {
					const x = s.x[i], y = s.y[i];
					if (!this.visible(x, y))
						continue;
					const X = F.px(x), Y = F.py(y);
					if (X < F.L || X > F.R || Y < F.T || Y > F.B)
						continue;
					const k = ((X / cell) | 0) * 4096 + ((Y / cell) | 0);
					let a = m.get(k);
					if (!a) m.set(k, a = []);
					a.push(i);
				}
				return { cell, m };
			});
		}

		hover(e) {
			if (this.drag || !this.cssW) return;
			const F = this.frame(), [px, py] = this.at(e);
			if (!this.grids) this.buildGrids(F);
			let best = null, bd = 12 * 12;
			this.series.forEach((s, j) => {
				const { cell, m } = this.grids[j];
				const cx = (px / cell) | 0, cy = (py / cell) | 0;
				for (let a = cx - 1; a <= cx + 1; a++)
					for (let b = cy - 1; b <= cy + 1; b++)
						for (const i of m.get(a * 4096 + b) || []) {
							const dx = F.px(s.x[i]) - px, dy = F.py(s.y[i]) - py, d = dx * dx + dy * dy;
							if (d < bd) { bd = d; best = { s, i }; }
						}
			});
			if (!best) { this.tip.hidden = true; return; }
			const s = best.s, i = best.i;
			const extra = s.label ? s.label(i) : "";
			this.tip.textContent = (s.name ? s.name + ": " : "") + this.opts.xlabel + " = " + fmt(s.x[i]) +
				", " + this.opts.ylabel + " = " + fmt(s.y[i]) + (extra ? " · " + extra : "");
			this.tip.hidden = false;
			this.tip.style.left = Math.min(px + 12, this.cssW - 260) + "px";
			this.tip.style.top = (py + 40) + "px";
		}

		fileName(ext) {
			return (this.opts.file || this.opts.title || "plot").replace(/[^A-Za-z0-9._-]+/g, "_") + "." + ext;
		}

		captionLines() {
			const c = typeof this.opts.caption === "function" ? this.opts.caption() : this.opts.caption;
			return (Array.isArray(c) ? c : c ? [c] : []).filter((t) => t);
		}

		/* The band under an exported plot: the legend's entries in rows, then the caption's
		 * lines. Drawn into g from y0 over width w; returns its height (measure: no drawing). */
		drawBand(g, w, y0, measure) {
			g.font = FONT;
			const items = this.legendEntries(), lines = this.captionLines();
			let x = 12, y = y0 + 8;
			const rowH = 16;
			if (items.length) {
				for (const it of items) {
					const iw = 22 + g.measureText(it.name).width + 14;
					if (x + iw > w - 8 && x > 12) { x = 12; y += rowH; }
					if (!measure) {
						g.strokeStyle = it.color;
						g.fillStyle = it.color;
						g.lineWidth = 2;
						g.setLineDash(it.dash || []);
						if (it.dash && it.dash.length) {
							g.beginPath(); g.moveTo(x, y + 6); g.lineTo(x + 16, y + 6); g.stroke();
						} else {
							g.fillRect(x + 3, y + 1, 10, 10);
						}
						g.setLineDash([]);
						g.fillStyle = "#24292f";
						g.textAlign = "left";
						g.textBaseline = "middle";
						g.fillText(it.name, x + 20, y + 6);
					}
					x += iw;
				}
				y += rowH;
			}
			/* caption lines, wrapped at spaces to the width */
			for (const line of lines) {
				let cur = "";
				const flush = () => {
					if (!measure) {
						g.fillStyle = "#57606a";
						g.textAlign = "left";
						g.textBaseline = "middle";
						g.fillText(cur, 12, y + 6);
					}
					y += 15;
					cur = "";
				};
				for (const word of String(line).split(" ")) {
					const t = cur ? cur + " " + word : word;
					if (cur && g.measureText(t).width > w - 24) { flush(); cur = word; } else cur = t;
				}
				if (cur) flush();
			}
			return y - y0 + 6;
		}

		/* The plot as it is shown, with the legend and caption under it, into context g
		 * (scaled by k); returns {w, h} in CSS pixels. */
		renderExport(makeCtx, k) {
			const w = this.cssW || this.canvas.clientWidth || 800, h = this.cssH || this.canvas.clientHeight || 300;
			const probe = this.measure || document.createElement("canvas").getContext("2d");
			const band = this.drawBand(probe, w, 0, true);
			const g = makeCtx(w, h + band);
			g.setTransform(k, 0, 0, k, 0, 0);
			const keepW = this.cssW, keepH = this.cssH;
			this.cssW = w;
			this.cssH = h;
			g.fillStyle = "#fff";
			g.fillRect(0, 0, w, h + band);
			this.render(g, w, h);
			this.drawBand(g, w, h, false);
			this.cssW = keepW;
			this.cssH = keepH;
			return g;
		}

		/* A canvas at 2x the CSS size with legend and caption: the PNG export. */
		exportCanvas() {
			let canvas = null;
			this.renderExport((w, h) => {
				canvas = document.createElement("canvas");
				canvas.width = Math.round(w * 2);
				canvas.height = Math.round(h * 2);
				return canvas.getContext("2d");
			}, 2);
			return canvas;
		}

		exportPNG() {
			this.exportCanvas().toBlob((b) => download(b, this.fileName("png")), "image/png");
		}

		/* The SVG text of the export (vector). */
		svgText() {
			return this.renderExport((w, h) => new SvgContext(w, h), 1).toString();
		}

		exportSVG() {
			download(new Blob([this.svgText()], { type: "image/svg+xml" }), this.fileName("svg"));
		}

		/* One row per sample: series name, x, y (and the series' extra columns). */
		csv() {
			const rows = ["series," + csvCell(this.opts.xlabel) + "," + csvCell(this.opts.ylabel)];
			for (const s of this.series)
				for (let i = 0; i < s.x.length; i++)
					rows.push(csvCell(s.name || "") + "," + s.x[i] + "," + s.y[i]);
			return rows.join("\n") + "\n";
		}

		exportCSV() {
			download(new Blob([this.opts.csv ? this.opts.csv() : this.csv()], { type: "text/csv" }),
				this.fileName("csv"));
		}

		/* Fraction of the plot area's pixels that differ from white (for tests). */
		inkFraction() {
			const F = this.frame(), dpr = window.devicePixelRatio || 1;
			const g = this.canvas.getContext("2d");
			const x = Math.ceil((F.L + 1) * dpr), y = Math.ceil((F.T + 1) * dpr);
			const w = Math.floor((F.R - F.L - 2) * dpr), h = Math.floor((F.B - F.T - 2) * dpr);
			const d = g.getImageData(x, y, w, h).data;
			let ink = 0;
			for (let i = 0; i < d.length; i += 4)
				if (d[i] < 200 && (d[i] !== d[i + 1] || d[i + 1] !== d[i + 2] || d[i] < 120))
					ink++;
			return ink / (w * h);
		}
	}

	/*
	 * The part of the canvas 2D API the plots use, writing SVG: paths are kept in absolute
	 * coordinates (the current transform applied to each point), text carries its transform,
	 * clip() opens a group clipped to the current path that restore() closes. Text is
	 * measured by a real canvas, so the layout is the canvas's.
	 */
	class SvgContext {
		constructor(w, h) {
			this.w = w;
			this.h = h;
			this.out = [];
			this.defs = [];
			this.m = [1, 0, 0, 1, 0, 0];
			this.stack = [];
			this.groups = 0;
			this.path = [];
			this.nclip = 0;
			this.fillStyle = "#000";
			this.strokeStyle = "#000";
			this.lineWidth = 1;
			this.lineJoin = "miter";
			this.font = FONT;
			this.textAlign = "start";
			this.textBaseline = "alphabetic";
			this.dash = [];
			this.meas = document.createElement("canvas").getContext("2d");
		}
		setTransform(a, b, c, d, e, f) { this.m = [a, b, c, d, e, f]; }
		translate(x, y) {
			const m = this.m;
			m[4] += m[0] * x + m[2] * y;
			m[5] += m[1] * x + m[3] * y;
		}
		rotate(t) {
			const [a, b, c, d, e, f] = this.m, co = Math.cos(t), si = Math.sin(t);
			this.m = [a * co + c * si, b * co + d * si, -a * si + c * co, -b * si + d * co, e, f];
		}
		pt(x, y) {
			const m = this.m;
			return r2(m[0] * x + m[2] * y + m[4]) + " " + r2(m[1] * x + m[3] * y + m[5]);
		}
		save() {
			this.stack.push({ m: this.m.slice(), groups: this.groups, fillStyle: this.fillStyle, strokeStyle: this.strokeStyle,
				lineWidth: this.lineWidth, font: this.font, textAlign: this.textAlign, textBaseline: this.textBaseline, dash: this.dash });
		}
		restore() {
			const s = this.stack.pop();
			if (!s) return;
			while (this.groups > s.groups) { this.out.push("</g>"); this.groups--; }
			Object.assign(this, { m: s.m, fillStyle: s.fillStyle, strokeStyle: s.strokeStyle, lineWidth: s.lineWidth,
				font: s.font, textAlign: s.textAlign, textBaseline: s.textBaseline, dash: s.dash });
		}
		setLineDash(a) { this.dash = a || []; }
		beginPath() { this.path = []; }
		moveTo(x, y) { this.path.push("M" + this.pt(x, y)); }
		lineTo(x, y) { this.path.push("L" + this.pt(x, y)); }
		closePath() { this.path.push("Z"); }
		rect(x, y, w, h) {
			this.path.push("M" + this.pt(x, y) + "L" + this.pt(x + w, y) + "L" + this.pt(x + w, y + h) + "L" + this.pt(x, y + h) + "Z");
		}
		scale() { return Math.hypot(this.m[0], this.m[1]); }
		fill() {
			if (this.path.length) this.out.push('<path d="' + this.path.join("") + '" fill="' + esc(this.fillStyle) + '"/>');
		}
		stroke() {
			if (!this.path.length) return;
			const dash = this.dash.length ? ' stroke-dasharray="' + this.dash.map((d) => d * this.scale()).join(" ") + '"' : "";
			this.out.push('<path d="' + this.path.join("") + '" fill="none" stroke="' + esc(this.strokeStyle) +
				'" stroke-width="' + r2(this.lineWidth * this.scale()) + '" stroke-linejoin="round"' + dash + "/>");
		}
		fillRect(x, y, w, h) { const keep = this.path; this.path = []; this.rect(x, y, w, h); this.fill(); this.path = keep; }
		strokeRect(x, y, w, h) { const keep = this.path; this.path = []; this.rect(x, y, w, h); this.stroke(); this.path = keep; }
		clip() {
			const id = "clip" + (this.nclip++);
			this.defs.push('<clipPath id="' + id + '"><path d="' + this.path.join("") + '"/></clipPath>');
			this.out.push('<g clip-path="url(#' + id + ')">');
			this.groups++;
		}
		measureText(t) { this.meas.font = this.font; return this.meas.measureText(t); }
		fillText(t, x, y) {
			const anchor = { left: "start", start: "start", center: "middle", right: "end", end: "end" }[this.textAlign] || "start";
			const base = { top: "hanging", middle: "central", bottom: "text-after-edge", alphabetic: "alphabetic" }[this.textBaseline] || "alphabetic";
			const m = this.m, X = m[0] * x + m[2] * y + m[4], Y = m[1] * x + m[3] * y + m[5];
			this.out.push('<text transform="matrix(' + [m[0], m[1], m[2], m[3], X, Y].map(r2).join(" ") + ')" text-anchor="' +
				anchor + '" dominant-baseline="' + base + '" style="font: ' + esc(this.font) + '" fill="' + esc(this.fillStyle) + '">' +
				esc(String(t)) + "</text>");
		}
		toString() {
			let tail = "";
			for (let i = 0; i < this.groups; i++) tail += "</g>";
			return '<?xml version="1.0" encoding="UTF-8"?>\n<svg xmlns="http://www.w3.org/2000/svg" width="' + r2(this.w) +
				'" height="' + r2(this.h) + '" viewBox="0 0 ' + r2(this.w) + " " + r2(this.h) + '">\n<defs>' + this.defs.join("") +
				"</defs>\n" + this.out.join("\n") + tail + "\n</svg>\n";
		}
	}

	function r2(v) {
		return String(Math.round(v * 100) / 100);
	}

	function esc(s) {
		return String(s).replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;").replace(/"/g, "&quot;");
	}

	function csvCell(s) {
		s = String(s);
		return /[",\n]/.test(s) ? '"' + s.replace(/"/g, '""') + '"' : s;
	}

	function download(blob, name) {
		const a = document.createElement("a");
		a.href = URL.createObjectURL(blob);
		a.download = name;
		document.body.append(a);
		a.click();
		a.remove();
		setTimeout(() => URL.revokeObjectURL(a.href), 1000);
	}

	global.GbPlot = { Plot, SvgContext, download, csvCell, fmt };
})(window);

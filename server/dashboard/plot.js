/*
 * plot.js: the dashboard's plots, drawn on one canvas each with no library.
 *
 * A plot holds series of two kinds: "line" (a polyline through x[i], y[i]; NaN breaks
 * it) and "points" (squares of `size` pixels). Points are drawn as one batched path per
 * series, so a bifurcation diagram of tens of thousands of points costs one fill; lines
 * are thinned to at most two vertices per pixel column (min and max) before stroking.
 *
 * Interaction: drag a rectangle to zoom (a drag that is mostly horizontal zooms x only),
 * the wheel zooms around the cursor, double-click restores the full view; hovering shows
 * the nearest point of any series (a per-series grid of screen cells makes that fast).
 * exportPNG() and exportCSV() download what is shown and the data behind it.
 *
 * Axes may be logarithmic (logY, logX): values <= 0 are then not drawn.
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
		return out.sort((p, q) => p - q);
	}

	function fmt(v) {
		if (v === 0)
			return "0";
		const a = Math.abs(v);
		if (a >= 1e5 || a < 1e-3)
			return v.toExponential(2).replace("e+", "e");
		return String(Number(v.toPrecision(5)));
	}

	class Plot {
		/* el: the element to fill; opts: {title, xlabel, ylabel, logX, logY, square} */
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
			const bar = document.createElement("div");
			bar.className = "plot-bar";
			bar.append(this.button("Reset zoom", () => this.reset()),
				this.button("PNG", () => this.exportPNG()),
				this.button("CSV", () => this.exportCSV()));
			this.legend = document.createElement("span");
			this.legend.className = "plot-legend";
			bar.prepend(this.legend);
			this.root.append(bar, this.canvas, this.tip);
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

		/* s: {name, kind: "line"|"points", x, y, color, size, width} */
		add(s) {
			this.series.push(Object.assign({ kind: "line", color: "#1f6feb", size: 2, width: 1.25 }, s));
			this.grids = null;
			this.cached = null;
			this.updateLegend();
			return this;
		}

		updateLegend() {
			this.legend.replaceChildren(...this.series.filter(s => s.name).map(s => {
				const item = document.createElement("span");
				const sw = document.createElement("i");
				sw.style.background = s.color;
				item.append(sw, document.createTextNode(s.name));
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
				for (let i = 0; i < s.x.length; i++) {
					const x = s.x[i], y = s.y[i];
					if (!isFinite(x) || !isFinite(y) || (lx && x <= 0) || (ly && y <= 0))
						continue;
					if (x < x0) x0 = x;
					if (x > x1) x1 = x;
					if (y < y0) y0 = y;
					if (y > y1) y1 = y;
				}
			}
			if (x0 > x1)
				return { x0: 0, x1: 1, y0: 0, y1: 1 };
			const grow = (a, b, log) => {
				if (log)
					return a === b ? [a / 2, b * 2] : [a / Math.pow(b / a, 0.03), b * Math.pow(b / a, 0.03)];
				const d = a === b ? (Math.abs(a) || 1) * 0.05 : (b - a) * 0.03;
				return [a - d, b + d];
			};
			[x0, x1] = grow(x0, x1, lx);
			[y0, y1] = grow(y0, y1, ly);
			return { x0, x1, y0, y1 };
		}

		/* Data -> pixel transforms for the current view and size. */
		frame() {
			const v = this.view || this.bounds();
			const w = this.cssW, h = this.cssH;
			const L = PAD.left, R = w - PAD.right, T = PAD.top, B = h - PAD.bottom;
			const f = (log) => log ? Math.log10 : (t) => t;
			const fx = f(this.opts.logX), fy = f(this.opts.logY);
			const ax = fx(v.x0), bx = fx(v.x1), ay = fy(v.y0), by = fy(v.y1);
			const sx = (R - L) / (bx - ax), sy = (B - T) / (by - ay);
			return {
				v, L, R, T, B,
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
			g.fillStyle = "#fff";
			g.fillRect(0, 0, w, h);
			const F = this.frame();
			this.drawAxes(g, F);
			g.save();
			g.beginPath();
			g.rect(F.L, F.T, F.R - F.L, F.B - F.T);
			g.clip();
			for (const s of this.series)
				(s.kind === "points" ? this.drawPoints : this.drawLine).call(this, g, F, s);
			g.restore();
			if (this.drag)
				this.drawDrag(g, F);
		}

		drawAxes(g, F) {
			const o = this.opts, v = F.v;
			g.font = FONT;
			g.strokeStyle = "#d8dee4";
			g.fillStyle = "#57606a";
			g.lineWidth = 1;
			const xt = o.logX ? ticksLog(v.x0, v.x1) : ticksLinear(v.x0, v.x1, Math.max(2, (F.R - F.L) / 90));
			const yt = o.logY ? ticksLog(v.y0, v.y1) : ticksLinear(v.y0, v.y1, Math.max(2, (F.B - F.T) / 50));
			g.textAlign = "center";
			g.textBaseline = "top";
			for (const t of xt) {
				const x = Math.round(F.px(t)) + 0.5;
				g.beginPath(); g.moveTo(x, F.T); g.lineTo(x, F.B); g.stroke();
				g.fillText(fmt(t), x, F.B + 4);
			}
			g.textAlign = "right";
			g.textBaseline = "middle";
			for (const t of yt) {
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
			g.font = "600 " + FONT;
			g.textBaseline = "top";
			g.fillText(o.title, (F.L + F.R) / 2, 6);
			g.font = FONT;
			g.save();
			g.translate(14, (F.T + F.B) / 2);
			g.rotate(-Math.PI / 2);
			g.textBaseline = "middle";
			g.fillText(o.ylabel, 0, 0);
			g.restore();
		}

		drawPoints(g, F, s) {
			const n = s.x.length, sz = s.size, h = sz / 2, lx = this.opts.logX, ly = this.opts.logY;
			g.fillStyle = s.color;
			g.beginPath();
			for (let i = 0; i < n; i++) {
				const x = s.x[i], y = s.y[i];
				if (!isFinite(x) || !isFinite(y) || (lx && x <= 0) || (ly && y <= 0))
					continue;
				g.rect(F.px(x) - h, F.py(y) - h, sz, sz);
			}
			g.fill();
		}

		/* A polyline, thinned to the min and max of each pixel column when dense. */
		drawLine(g, F, s) {
			const n = s.x.length, lx = this.opts.logX, ly = this.opts.logY;
			g.strokeStyle = s.color;
			g.lineWidth = s.width;
			g.lineJoin = "round";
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
				if (!isFinite(x) || !isFinite(y) || (lx && x <= 0) || (ly && y <= 0)) {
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
				}
				this.draw();
			});
			c.addEventListener("dblclick", () => this.reset());
			c.addEventListener("wheel", (e) => {
				e.preventDefault();
				const F = this.frame(), [px, py] = this.at(e), k = e.deltaY > 0 ? 1.25 : 0.8;
				const zoom = (a, b, p, to, from, log) => {
					const m = log ? Math.log10(p) : p, A = log ? Math.log10(a) : a, B = log ? Math.log10(b) : b;
					const na = m + (A - m) * k, nb = m + (B - m) * k;
					return log ? [Math.pow(10, na), Math.pow(10, nb)] : [na, nb];
				};
				const [x0, x1] = zoom(F.v.x0, F.v.x1, F.dx(px), 0, 0, this.opts.logX);
				const [y0, y1] = zoom(F.v.y0, F.v.y1, F.dy(py), 0, 0, this.opts.logY);
				this.view = { x0, x1, y0, y1 };
				this.draw();
			}, { passive: false });
			c.addEventListener("mousemove", (e) => this.hover(e));
			c.addEventListener("mouseleave", () => { this.tip.hidden = true; });
		}

		/* Screen-cell grids of each series for the current frame (built on demand). */
		buildGrids(F) {
			const cell = 16, lx = this.opts.logX, ly = this.opts.logY;
			this.grids = this.series.map((s) => {
				const m = new Map();
				for (let i = 0; i < s.x.length; i++) {
					const x = s.x[i], y = s.y[i];
					if (!isFinite(x) || !isFinite(y) || (lx && x <= 0) || (ly && y <= 0))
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

		exportPNG() {
			this.canvas.toBlob((b) => download(b, this.fileName("png")), "image/png");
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

	global.GbPlot = { Plot, download, csvCell, fmt };
})(window);

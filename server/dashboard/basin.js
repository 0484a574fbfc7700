/*
 * basin.js: the basin kind's result in the dashboard (the paper's Figs 13-17).
 *
 * The map is drawn as an image on a canvas: one rectangle a cell of the plane shown (a
 * section scene's two ranged axes; a 3-D grid shows one x1 slice at a time, chosen by a
 * slider), a colour per attractor (white: unknown), the attractors' section points on
 * top as black crosses (beta wrapped). Hovering a cell says its state and its label.
 * Dragging a window submits a zoom job: the same spec with the window's ranges (the same
 * counts) and "attractors": {"from_job": this job's id}, so that the window maps against
 * the parent's attractors (the service inlines their points); the new job is then opened.
 * The labels arrive deflated (zlib) and base64-encoded; they are inflated with the
 * browser's DecompressionStream("deflate").
 *
 * Presets of Figs 13-17 sit in a select of their own under the form's presets (a section
 * scene fixes an axis to a number, which the form's range fields cannot hold: the preset
 * goes to the JSON text, which Submit then sends).
 *
 * Hooks: app.js calls GbBasin.render(main, side, doc, res, dashboard) for a basin result;
 * index.html loads this file before app.js. Nothing else in the page depends on it.
 */
(function (global) {
	"use strict";

	const PI = Math.PI;
	/* unknown, then attractors 1, 2, ...: as tests/figures/pngplot.py's maps */
	const COLOURS = ["#ffffff", "#96b9f0", "#f5af82", "#a0d796", "#d7a0d7", "#e1d778",
		"#8cd2d2", "#c8c8c8"];
	const AXES = ["x1", "beta", "beta_dot"];

	function colour(label) {
		return COLOURS[Math.min(label, COLOURS.length - 1)];
	}

	function el(tag, attrs, ...kids) {
		const e = document.createElement(tag);
		for (const [k, v] of Object.entries(attrs || {})) {
			if (k === "class") e.className = v;
			else if (k === "text") e.textContent = v;
			else if (v !== undefined && v !== null && v !== false) e.setAttribute(k, v === true ? "" : v);
		}
		e.append(...kids.filter((k) => k !== null && k !== undefined));
		return e;
	}

	function num(v, d) {
		return typeof v === "number" && isFinite(v) ? v.toFixed(d === undefined ? 3 : d) : "-";
	}

	/* The labels' bytes: base64, then zlib inflate. */
	async function inflate(b64) {
		const bin = atob(b64), z = new Uint8Array(bin.length);
		for (let i = 0; i < bin.length; i++) z[i] = bin.charCodeAt(i);
		const s = new Blob([z]).stream().pipeThrough(new DecompressionStream("deflate"));
		return new Uint8Array(await new Response(s).arrayBuffer());
	}

	/* An axis of the result's grid as {from, to, count} (a fixed value: count 1). */
	function axisOf(grid, name) {
		const a = grid[name];
		return typeof a === "number" ? { from: a, to: a, count: 1 } : a;
	}

	function axisValue(a, i) {
		return a.count > 1 ? a.from + (a.to - a.from) * i / (a.count - 1) : a.from;
	}

	function wrap(b) {
		return b - 2 * PI * Math.floor((b + PI) / (2 * PI));
	}

	/*
	 * The map of one basin result into main (a canvas and its controls) and side (the
	 * attractors' table, the fractal measures). dash: window.gimbalDashboard (openJob,
	 * refreshList, state for the service's URL and token).
	 */
	function render(main, side, doc, res, dash) {
		const grid = res.grid || {};
		const ax = AXES.map((n) => axisOf(grid, n));
		const n = ax.map((a) => a.count);
		/* the plane: the two last ranged axes (beta, beta_dot for a 3-D grid) */
		const ranged = [0, 1, 2].filter((k) => n[k] > 1);
		const hx = ranged.length >= 2 ? ranged[ranged.length - 2] : 1;
		const hy = ranged.length >= 2 ? ranged[ranged.length - 1] : 2;
		const sliceAxis = [0, 1, 2].find((k) => k !== hx && k !== hy);
		const attrs = res.attractors || [];
		const box = el("div", { class: "basin" });
		const canvas = el("canvas", { class: "basin-map", width: 480, height: 480,
			style: "display:block;width:100%;max-width:480px;image-rendering:pixelated;cursor:crosshair;border:1px solid #d0d7de" });
		const hover = el("p", { class: "note basin-hover", text: "hover a cell for its state and label" });
		const status = el("p", { class: "note basin-status",
			text: "drag a window to map it against these attractors (a zoom job)" });
		const slider = el("input", { type: "range", min: 0, max: Math.max(0, n[sliceAxis] - 1),
			value: Math.floor(n[sliceAxis] / 2), class: "basin-slice" });
		const sliceText = el("span", { class: "note" });
		box.append(el("h3", { text: "Basins: " + AXES[hx] + " across, " + AXES[hy] + " up" }));
		if (n[sliceAxis] > 1)
			box.append(el("label", { class: "inline" }, AXES[sliceAxis] + " slice ", slider, " ", sliceText));
		box.append(canvas, hover, status);
		main.append(box);
		side.push(attractorTable(attrs));
		if (res.fractal) side.push(kvTable("Fractal boundary", res.fractal, ["rule"]));
		side.push(kvTable("Map", { method: res.method, cells: grid.cells, unknown_share: res.unknown_share,
			boundary_share: res.boundary_share, beta_periodic: grid.beta_periodic }, []));
		let labels = null;
		const g = canvas.getContext("2d");
		const W = canvas.width, H = canvas.height;
		const cw = W / n[hx], ch = H / n[hy];

		function cellIndex(i) {
			/* i[k]: index along axis k */
			return (i[0] * n[1] + i[1]) * n[2] + i[2];
		}

		function at(px, py) {
			const i = [0, 0, 0];
			i[sliceAxis] = Number(slider.value);
			i[hx] = Math.min(n[hx] - 1, Math.max(0, Math.floor(px / cw)));
			i[hy] = Math.min(n[hy] - 1, Math.max(0, Math.floor((H - py) / ch)));
			return i;
		}

		function toPx(k, v) {
			const a = ax[k], c = k === hx ? n[hx] : n[hy], s = k === hx ? cw : ch;
			/* cell centres at the grid points */
			const u = a.count > 1 ? (v - a.from) / (a.to - a.from) * (c - 1) : 0;
			return k === hx ? (u + 0.5) * s : H - (u + 0.5) * s;
		}

		function draw(sel) {
			g.fillStyle = "#ffffff";
			g.fillRect(0, 0, W, H);
			if (labels) {
				const i = [0, 0, 0];
				i[sliceAxis] = Number(slider.value);
				for (let a = 0; a < n[hx]; a++)
					for (let b = 0; b < n[hy]; b++) {
						i[hx] = a;
						i[hy] = b;
						g.fillStyle = colour(labels[cellIndex(i)]);
						g.fillRect(Math.floor(a * cw), Math.floor(H - (b + 1) * ch), Math.ceil(cw), Math.ceil(ch));
					}
			}
			g.strokeStyle = "#000000";
			g.lineWidth = 1.5;
			for (const t of attrs)
				for (const p of t.points || []) {
					const v = [p[0], p[1], p[2]];
					if (hx === 1 || hy === 1) v[1] = wrap(v[1]);
					const x = toPx(hx, v[hx]), y = toPx(hy, v[hy]);
					if (x < 0 || x > W || y < 0 || y > H) continue;
					g.beginPath();
					g.moveTo(x - 5, y); g.lineTo(x + 5, y);
					g.moveTo(x, y - 5); g.lineTo(x, y + 5);
					g.stroke();
				}
			if (sel) {
				g.strokeStyle = "#000000";
				g.setLineDash([4, 3]);
				g.strokeRect(sel.x0, sel.y0, sel.x1 - sel.x0, sel.y1 - sel.y0);
				g.setLineDash([]);
			}
			sliceText.textContent = n[sliceAxis] > 1 ? AXES[sliceAxis] + " = " +
				num(axisValue(ax[sliceAxis], Number(slider.value))) : "";
		}

		function describe(i) {
			const lab = labels ? labels[cellIndex(i)] : 0;
			const t = attrs.find((a) => a.id === lab);
			const st = [0, 1, 2].map((k) => AXES[k] + " " + num(axisValue(ax[k], i[k])));
			return "(" + st.join(", ") + "): " + (lab === 0 ? "unknown" : "attractor " + lab +
				(t ? " (" + (t.type === "periodic" ? "period " + t.period + ", winding " + num(t.winding, 0)
					: "recurrent") + ")" : ""));
		}

		let drag = null;
		const pos = (e) => {
			const r = canvas.getBoundingClientRect();
			return [(e.clientX - r.left) * W / r.width, (e.clientY - r.top) * H / r.height];
		};
		canvas.addEventListener("mousemove", (e) => {
			const [x, y] = pos(e);
			const i = at(x, y);
			canvas.dataset.cell = String(cellIndex(i));
			canvas.dataset.label = String(labels ? labels[cellIndex(i)] : "");
			hover.textContent = describe(i);
			if (drag) {
				drag.x1 = x;
				drag.y1 = y;
				draw({ x0: Math.min(drag.x0, x), y0: Math.min(drag.y0, y), x1: Math.max(drag.x0, x),
					y1: Math.max(drag.y0, y) });
			}
		});
		canvas.addEventListener("mousedown", (e) => {
			const [x, y] = pos(e);
			drag = { x0: x, y0: y, x1: x, y1: y };
		});
		canvas.addEventListener("mouseleave", () => { if (drag) { drag = null; draw(); } });
		canvas.addEventListener("mouseup", (e) => {
			if (!drag) return;
			const [x, y] = pos(e), d = drag;
			drag = null;
			draw();
			if (Math.abs(x - d.x0) < 6 || Math.abs(y - d.y0) < 6) return;   /* a click, no window */
			const i0 = at(Math.min(x, d.x0), Math.max(y, d.y0)), i1 = at(Math.max(x, d.x0), Math.min(y, d.y0));
			zoom(i0, i1);
		});
		slider.addEventListener("input", () => draw());

		/* The window of cells i0 .. i1 (corners) as a zoom job against this job. */
		async function zoom(i0, i1) {
			const spec = JSON.parse(JSON.stringify(doc.spec || {}));
			spec.grid = spec.grid || {};
			for (const k of [hx, hy]) {
				const a = ax[k], lo = Math.min(i0[k], i1[k]), hi = Math.max(i0[k], i1[k]);
				if (hi <= lo) { status.textContent = "the window must span at least two cells each way"; return; }
				spec.grid[AXES[k]] = { from: axisValue(a, lo), to: axisValue(a, hi), count: a.count };
			}
			if (n[sliceAxis] > 1 && ranged.length === 3) {
				/* a 3-D grid: the window on the slice shown, as a section scene */
				spec.grid[AXES[sliceAxis]] = axisValue(ax[sliceAxis], Number(slider.value));
			}
			spec.attractors = { from_job: doc.id };
			status.textContent = "submitting the zoom…";
			canvas.dataset.zoom = JSON.stringify(spec.grid);
			const st = (dash && dash.state) || {};
			const h = { "Content-Type": "application/json" };
			if (st.token) h.Authorization = "Bearer " + st.token;
			try {
				const r = await fetch((st.api || "") + "/v1/jobs", { method: "POST", headers: h, body: JSON.stringify(spec) });
				const d = await r.json().catch(() => null);
				if (r.status !== 200 && r.status !== 202) {
					status.textContent = "zoom refused: " + ((d && d.detail) || "HTTP " + r.status);
					return;
				}
				status.textContent = "zoom job " + d.id.slice(0, 12) + " submitted";
				if (dash && dash.refreshList) dash.refreshList();
				if (dash && dash.openJob) dash.openJob(d.id);
			} catch (e) {
				status.textContent = "the service could not be reached (" + e.message + ")";
			}
		}

		draw();
		if (res.labels && res.labels.data !== undefined)
			inflate(res.labels.data).then((l) => {
				labels = l;
				draw();
				canvas.dataset.ready = "1";
			}).catch((e) => { hover.textContent = "the labels could not be read: " + e.message; });
	}

	function attractorTable(attrs) {
		const tb = el("tbody");
		for (const a of attrs)
			tb.append(el("tr", {},
				el("td", {}, el("span", { class: "swatch", style: "display:inline-block;width:10px;height:10px;border:1px solid #888;background:" + colour(a.id) }), " " + a.id),
				el("td", { text: a.type === "periodic" ? "P" + a.period : "recurrent" }),
				el("td", { text: num(a.winding, 2) }),
				el("td", { text: num(a.fraction) + " ± " + num(a.fraction_uncertainty) }),
				el("td", { text: (a.verified ? "verified" : "unverified") + (a.given ? ", given" : "") })));
		return el("section", { class: "block basin-attractors" }, el("h3", { text: "Attractors" }),
			el("table", { class: "periods" }, el("thead", {}, el("tr", {},
				...["id", "type", "winding", "fraction", ""].map((t) => el("th", { text: t })))), tb));
	}

	function kvTable(title, o, skip) {
		const dl = el("dl", { class: "kv" });
		for (const [k, v] of Object.entries(o || {})) {
			if (skip.includes(k) || v === undefined || (v !== null && typeof v === "object")) continue;
			dl.append(el("dt", { text: k }), el("dd", { text: typeof v === "number" ? String(Number(v.toPrecision(6))) : String(v) }));
		}
		return el("section", { class: "block" }, el("h3", { text: title }), dl);
	}

	/* ---------------- presets of Figs 13-17 ------------------------------------------ */

	const scene = (gamma, x1, beta, bdot) => ({
		kind: "basin", model: { gamma },
		grid: { x1, beta: { from: beta[0], to: beta[1], count: 61 }, beta_dot: { from: bdot[0], to: bdot[1], count: 61 } },
	});
	const FULL = [-PI, PI], BD = [-3, 3];
	const PRESETS = [
		{ id: "fig13", label: "Fig. 13: basins at gamma 2.7, x1 = 0", spec: scene(2.7, 0, FULL, BD),
			note: "61 x 61 section scene (lazy MICM); the captions' other sections: x1 = -2, 2." },
		{ id: "fig14", label: "Fig. 14: basins at gamma 2.85, x1 = 0", spec: scene(2.85, 0, FULL, BD),
			note: "Other sections of the caption: x1 = -1, 1." },
		{ id: "fig15", label: "Fig. 15: basins at gamma 2.89, x1 = 0", spec: scene(2.89, 0, FULL, BD),
			note: "Other sections of the caption: x1 = -1, 1." },
		{ id: "fig16", label: "Fig. 16: basins at gamma 2.91, x1 = 0", spec: scene(2.91, 0, FULL, BD),
			note: "R+ and R- coexist: a fractal-looking boundary. Drag a window on its map to zoom (Fig. 17)." },
		{ id: "fig17", label: "Fig. 17: a zoom into the gamma 2.91 boundary", spec: scene(2.91, 0, [-2.9322, -2.0944], [1.7, 2.5]),
			note: "The window of tests/figures' Fig. 17; its attractors are found on their own here. To map it " +
				"against Fig. 16's attractors, drag the window on that job's map instead (from_job)." },
	];

	/* The presets' select, under the form's presets; a choice goes through the page's loadSpec. */
	function mountPresets() {
		const anchor = document.getElementById("preset-note");
		const dash = global.gimbalDashboard;
		if (!anchor || !dash || document.getElementById("basin-preset")) return;
		const s = el("select", { id: "basin-preset" }, new Option("(none)", ""),
			...PRESETS.map((p) => new Option(p.label, p.id)));
		const note = el("p", { class: "note", id: "basin-preset-note" });
		s.addEventListener("change", () => {
			const p = PRESETS.find((x) => x.id === s.value);
			note.textContent = p ? p.note : "";
			if (p) dash.loadSpec(p.spec);
		});
		anchor.after(el("div", { class: "row" }, el("label", { for: "basin-preset", text: "Basin preset" }), s), note);
	}

	global.GbBasin = { render, PRESETS, inflate };
	document.addEventListener("DOMContentLoaded", mountPresets);
	global.addEventListener("load", mountPresets);
})(window);

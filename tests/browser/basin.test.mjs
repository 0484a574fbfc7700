/*
 * basin.test.mjs: the dashboard's basin map (server/dashboard/basin.js) in a real
 * browser, against `gimbal serve` on a free port with its own temporary database.
 *
 *   node --test basin.test.mjs            (GIMBAL=path/to/gimbal, default build/release/gimbal)
 *
 * What it checks: the basin presets of Figs 13-17 are offered and one loads its spec
 * (x1 fixed: into the JSON text the page sends); a 30 x 30 scene at gamma 2.91 (R+ and
 * R-) is drawn as an image: every cell's colour is its label's (the canvas's pixels at
 * the cells' centres against the labels the test inflates itself from the result), the
 * attractors' points are drawn on top (black); hovering a cell names its state and label
 * (the label of the cell under the mouse, computed here from the result); dragging a
 * window submits a zoom job whose canonical spec holds the window's ranges and the
 * parent's attractors' points (from_job inlined by the service), which is opened and maps
 * every cell to the parent's attractor ids (given, no cell unknown). The scene has an even
 * count so that no node sits on the hanging equilibrium (0, 0, 0): a node there gives an
 * unverified candidate (which from_job does not inline), and the zoom's ids would then be
 * the parent's shifted by one. No console error.
 * A screenshot of each map goes to build/browser/.
 */
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import zlib from "node:zlib";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, "../..");
const GIMBAL = path.resolve(root, process.env.GIMBAL || "build/release/gimbal");
const CHROMIUM = process.env.GB_CHROMIUM || "/usr/bin/chromium";
const ARTIFACTS = path.resolve(root, process.env.GB_BROWSER_ARTIFACTS || "build/browser");
const ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
	"--disable-background-networking", "--disable-component-update", "--disable-sync"];
const COLOURS = ["#ffffff", "#96b9f0", "#f5af82", "#a0d796", "#d7a0d7", "#e1d778", "#8cd2d2", "#c8c8c8"];

let daemon, base, tmp, context, page;
const consoleErrors = [];

function startDaemon() {
	return new Promise((resolve, reject) => {
		const p = spawn(GIMBAL, ["serve", "--port", "0", "--db", path.join(tmp, "gimbal.db"), "--workers", "2"],
			{ stdio: ["ignore", "pipe", "pipe"] });
		let out = "", err = "";
		const timer = setTimeout(() => reject(new Error("no 'listening' line in 10 s: " + out + err)), 10000);
		p.stderr.on("data", (d) => { err += d; });
		p.stdout.on("data", (d) => {
			out += d;
			const m = /gimbal: listening on (http:\/\/\S+)/.exec(out);
			if (m) { clearTimeout(timer); resolve({ proc: p, url: m[1].replace(/\/$/, "") }); }
		});
		p.on("exit", (code) => { clearTimeout(timer); reject(new Error("gimbal exited " + code + ": " + err)); });
		p.on("error", reject);
	});
}

async function api(method, p, body) {
	const r = await fetch(base + p, { method, headers: body ? { "Content-Type": "application/json" } : {},
		body: body ? JSON.stringify(body) : undefined });
	return { status: r.status, doc: await r.json().catch(() => null) };
}

async function waitDone(id, s = 120) {
	const until = Date.now() + s * 1000;
	for (;;) {
		const r = await api("GET", "/v1/jobs/" + id);
		if (["done", "failed", "cancelled"].includes(r.doc.status)) return r.doc;
		if (Date.now() > until) throw new Error("job " + id + " not finished in " + s + " s");
		await new Promise((r) => setTimeout(r, 100));
	}
}

function labelsOf(res) {
	return zlib.inflateSync(Buffer.from(res.labels.data, "base64"));
}

async function shot(name) {
	fs.mkdirSync(ARTIFACTS, { recursive: true });
	await page.locator("#result .basin").screenshot({ path: path.join(ARTIFACTS, name) });
}

/* Colours of the map's canvas at the centres of the n x n cells, as "#rrggbb". */
async function cellColours(n) {
	return page.$eval("#result canvas.basin-map", (c, n) => {
		const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data, out = [];
		const hex = (v) => v.toString(16).padStart(2, "0");
		for (let j = 0; j < n; j++)
			for (let k = 0; k < n; k++) {
				const x = Math.floor((j + 0.5) * c.width / n), y = Math.floor(c.height - (k + 0.5) * c.height / n);
				const o = 4 * (y * c.width + x);
				out.push("#" + hex(d[o]) + hex(d[o + 1]) + hex(d[o + 2]));
			}
		return out;
	}, n);
}

before(async () => {
	assert.ok(fs.existsSync(GIMBAL), "no gimbal program at " + GIMBAL);
	assert.ok(fs.existsSync(CHROMIUM), "no " + CHROMIUM);
	tmp = fs.mkdtempSync(path.join(os.tmpdir(), "gimbal-basin-"));
	daemon = await startDaemon();
	base = daemon.url;
	context = await chromium.launchPersistentContext(path.join(tmp, "profile"), {
		executablePath: CHROMIUM, headless: true, args: ARGS, viewport: { width: 1400, height: 1000 },
	});
	page = context.pages()[0] || await context.newPage();
	page.setDefaultTimeout(60000);
	page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });
	page.on("pageerror", (e) => consoleErrors.push("page error: " + e.message));
	await page.goto(base + "/");
	await page.waitForSelector("#conn.ok");
	await page.waitForSelector('#fields[data-source="schema"]');
});

after(async () => {
	if (context) await context.close();
	if (daemon) {
		daemon.proc.kill("SIGTERM");
		await new Promise((r) => { daemon.proc.once("exit", r); setTimeout(r, 5000); });
	}
	if (tmp) fs.rmSync(tmp, { recursive: true, force: true });
});

test("the basin presets of Figs 13-17 are offered and load their spec", async () => {
	const labels = await page.$$eval("#basin-preset option", (os) => os.map((o) => o.textContent));
	for (const n of [13, 14, 15, 16, 17])
		assert.ok(labels.some((t) => t.startsWith("Fig. " + n)), "a basin preset for Fig. " + n + ": " + labels);
	await page.selectOption("#basin-preset", "fig16");
	const [want, sent] = await page.evaluate(() => {
		const want = window.GbBasin.PRESETS.find((p) => p.id === "fig16").spec;
		const raw = document.getElementById("raw-use").checked;
		return [want, raw ? JSON.parse(document.getElementById("raw").value) : window.gimbalDashboard.formSpec()];
	});
	assert.deepEqual(sent.grid, want.grid);
	assert.equal(sent.model.gamma, 2.91);
	assert.equal(sent.kind, "basin");
	await page.selectOption("#basin-preset", "");
	assert.deepEqual(consoleErrors, []);
});

test("a basin map: colours are the labels, hover names the cell, a dragged window zooms against its attractors", async () => {
	const N = 30;   /* even: no grid node on the hanging equilibrium (0, 0, 0), see below */
	const spec = { kind: "basin", model: { gamma: 2.91 }, check_cells: 0,
		grid: { x1: 0, beta: { from: -Math.PI, to: Math.PI, count: N }, beta_dot: { from: -3, to: 3, count: N } } };
	const sub = await api("POST", "/v1/jobs", spec);
	assert.ok(sub.status === 202 || sub.status === 200, JSON.stringify(sub.doc));
	const id = sub.doc.id;
	assert.equal((await waitDone(id)).status, "done");
	const res = (await api("GET", "/v1/jobs/" + id + "/result")).doc;
	const lab = labelsOf(res);
	const ids = new Set(lab);
	assert.ok(ids.has(1) && ids.has(2), "R+ and R- both label cells");
	await page.evaluate((id) => window.gimbalDashboard.openJob(id), id);
	await page.waitForSelector("#result canvas.basin-map[data-ready='1']");
	/* every cell's colour is its label's (crosses aside: compare where no cross is) */
	const cols = await cellColours(N);
	let same = 0, black = 0;
	for (let c = 0; c < N * N; c++) {
		if (cols[c] === COLOURS[lab[c]]) same++;
		if (cols[c] === "#000000") black++;
	}
	assert.ok(same >= N * N - 10, "cells drawn in their label's colour: " + same + " of " + (N * N));
	const ink = await page.$eval("#result canvas.basin-map", (c) => {
		const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
		let n = 0;
		for (let i = 0; i < d.length; i += 4) if (d[i] < 40 && d[i + 1] < 40 && d[i + 2] < 40) n++;
		return n;
	});
	assert.ok(ink > 20, "the attractors' points are drawn on top (" + ink + " dark pixels)");
	await shot("basin_map.png");
	/* hover: the cell under the mouse (j along beta, k along beta_dot) */
	const box = await page.locator("#result canvas.basin-map").boundingBox();
	for (const [j, k] of [[5, 7], [20, 25], [15, 15]]) {
		const x = box.x + (j + 0.5) * box.width / N, y = box.y + box.height - (k + 0.5) * box.height / N;
		await page.mouse.move(x, y);
		const [text, cell, label] = await page.evaluate(() => {
			const c = document.querySelector("#result canvas.basin-map");
			return [document.querySelector("#result .basin-hover").textContent, c.dataset.cell, c.dataset.label];
		});
		assert.equal(Number(cell), j * N + k, "the hovered cell");
		assert.equal(Number(label), lab[j * N + k], "its label");
		const beta = -Math.PI + 2 * Math.PI * j / (N - 1);
		assert.ok(text.includes("beta " + beta.toFixed(3)), "hover names the state: " + text);
		assert.ok(lab[j * N + k] === 0 ? text.includes("unknown") : text.includes("attractor " + lab[j * N + k]), text);
	}
	/* drag a window of cells 4..12 (beta) x 18..26 (beta_dot) */
	const px = (j, k) => [box.x + (j + 0.5) * box.width / N, box.y + box.height - (k + 0.5) * box.height / N];
	const [xa, ya] = px(4, 26), [xb, yb] = px(12, 18);
	await page.mouse.move(xa, ya);
	await page.mouse.down();
	await page.mouse.move((xa + xb) / 2, (ya + yb) / 2);
	await page.mouse.move(xb, yb);
	await page.mouse.up();
	await page.waitForFunction((pid) => {
		const r = document.getElementById("result");
		return r.dataset.id && r.dataset.id !== pid;
	}, id);
	const zid = await page.$eval("#result", (r) => r.dataset.id);
	const zdoc = await waitDone(zid);
	assert.equal(zdoc.status, "done", JSON.stringify(zdoc.error));
	const g = zdoc.spec.grid;
	const v = (i, a, b, n) => a + (b - a) * i / (n - 1);
	assert.ok(Math.abs(g.beta.from - v(4, -Math.PI, Math.PI, N)) < 1e-9 && Math.abs(g.beta.to - v(12, -Math.PI, Math.PI, N)) < 1e-9,
		"the window's beta range: " + JSON.stringify(g.beta));
	assert.ok(Math.abs(g.beta_dot.from - v(18, -3, 3, N)) < 1e-9 && Math.abs(g.beta_dot.to - v(26, -3, 3, N)) < 1e-9,
		"the window's beta_dot range: " + JSON.stringify(g.beta_dot));
	assert.ok(Array.isArray(zdoc.spec.attractors) && zdoc.spec.attractors.length === 2,
		"the canonical spec holds the parent's attractors: " + JSON.stringify(zdoc.spec.attractors));
	for (let a = 0; a < 2; a++)
		for (let c = 0; c < 3; c++)
			assert.ok(Math.abs(zdoc.spec.attractors[a].points[0][c] - res.attractors[a].points[0][c]) < 1e-12,
				"parent's point: " + JSON.stringify([zdoc.spec.attractors, res.attractors.map((t) => t.points)]));
	const zres = (await api("GET", "/v1/jobs/" + zid + "/result")).doc;
	assert.ok(zres.attractors[0].given && zres.attractors[1].given, "the zoom's attractors 1, 2 are the given ones");
	assert.equal(zres.attractors[0].winding, res.attractors[0].winding);
	assert.equal(zres.unknown_share, 0, "no cell of the window is unknown");
	await page.waitForSelector("#result canvas.basin-map[data-ready='1']");
	await shot("basin_zoom.png");
	assert.deepEqual(consoleErrors, []);
});

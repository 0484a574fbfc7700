/*
 * dashboard.test.mjs: the dashboard in a real browser. Headless Debian chromium
 * (/usr/bin/chromium) driven by playwright-core, against `gimbal serve` on a free port
 * with its own temporary database.
 *
 *   node --test dashboard.test.mjs            (GIMBAL=path/to/gimbal, default build/release/gimbal)
 *
 * What it checks: the page loads from the daemon with no console error; each kind's form
 * is built from the served OpenAPI document (a property added to the schema appears,
 * one removed disappears; without the document the page falls back to the JSON text);
 * every preset fits its form; a small version of the Fig. 2 preset runs and its
 * bifurcation diagram is drawn (the canvas's pixels are read); bad specs put the
 * service's error next to the field its pointer names; a running job's progress arrives
 * live over the event stream and Cancel stops it; the same page hosted on another origin
 * works against the service through CORS. The paper's figures: the presets of Figs 2 and
 * 3 follow R+ and R- (windings +1 and -1 where the report has both attractors), both
 * branches drawn together in one overlay, an IHB branch diagram (Fig. 11) with its stable
 * and unstable parts styled apart and its folds and doublings labelled, exports (SVG, PNG
 * at 2x with legend and parameters), a click on a diagram opening a simulate job there,
 * the jobs list's key parameters, progress drawn while a sweep runs (its bar never
 * going back, its stage and gamma named, its finished values drawn as the diagram grows
 * before the job is done). The tests leave
 * screenshots in build/browser/ (the CI artifact), one of each kind's form among them.
 */
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import fs from "node:fs";
import http from "node:http";
import os from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, "../..");
const GIMBAL = path.resolve(root, process.env.GIMBAL || "build/release/gimbal");
const CHROMIUM = process.env.GB_CHROMIUM || "/usr/bin/chromium";
const ARTIFACTS = path.resolve(root, process.env.GB_BROWSER_ARTIFACTS || "build/browser");
/* The flags this machine needs as root, and no traffic of Chromium's own. */
const ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
	"--disable-background-networking", "--disable-component-update", "--disable-sync"];

let daemon, base, tmp, context, page;
const consoleErrors = [];
/* Console errors that a step expects (the browser logs every 4xx of fetch()). */
let expected = [];
let staticHost = null;     /* server/dashboard/ served from another origin */
let otherOrigin = "";      /* its origin, which the daemon is told to allow */

function startDaemon(allowOrigin) {
	return new Promise((resolve, reject) => {
		const db = path.join(tmp, "gimbal.db");
		const p = spawn(GIMBAL, ["serve", "--port", "0", "--db", db, "--workers", "2",
			"--allow-origin", allowOrigin],
			{ stdio: ["ignore", "pipe", "pipe"] });
		let out = "", err = "";
		const timer = setTimeout(() => reject(new Error("no 'listening' line in 10 s: " + out + err)), 10000);
		p.stderr.on("data", (d) => { err += d; });
		p.stdout.on("data", (d) => {
			out += d;
			const m = /gimbal: listening on (http:\/\/\S+)/.exec(out);
			if (m) {
				clearTimeout(timer);
				resolve({ proc: p, url: m[1].replace(/\/$/, ""), stderr: () => err });
			}
		});
		p.on("exit", (code) => { clearTimeout(timer); reject(new Error("gimbal exited " + code + ": " + err)); });
		p.on("error", reject);
	});
}

/* A plain static server of server/dashboard/ on another port: another origin. */
function startStaticHost() {
	const dir = path.join(root, "server/dashboard");
	const types = { ".html": "text/html", ".js": "text/javascript", ".css": "text/css", ".svg": "image/svg+xml" };
	const srv = http.createServer((req, res) => {
		const name = new URL(req.url, "http://x").pathname.replace(/^\/+/, "") || "index.html";
		const file = path.join(dir, path.basename(name));
		if (!fs.existsSync(file)) { res.writeHead(404); res.end(); return; }
		res.writeHead(200, { "Content-Type": types[path.extname(file)] || "application/octet-stream" });
		res.end(fs.readFileSync(file));
	});
	return new Promise((resolve) => srv.listen(0, "127.0.0.1", () => resolve(srv)));
}

async function shot(name, selector) {
	fs.mkdirSync(ARTIFACTS, { recursive: true });
	if (selector) await page.locator(selector).screenshot({ path: path.join(ARTIFACTS, name) });
	else await page.screenshot({ path: path.join(ARTIFACTS, name), fullPage: true });
}

/* The legends of the form's top-level fieldsets. */
function legends() {
	return page.$$eval("#fields > fieldset > legend", (ls) => ls.map((l) => l.textContent.trim()));
}

/* How many pixels of the canvas inside el are clearly coloured (not white or grey). */
async function inkOf(selector) {
	return page.$eval(selector, (c) => {
		const g = c.getContext("2d"), d = g.getImageData(0, 0, c.width, c.height).data;
		let n = 0;
		for (let i = 0; i < d.length; i += 4) {
			const r = d[i], gg = d[i + 1], b = d[i + 2];
			if (Math.max(r, gg, b) - Math.min(r, gg, b) > 60) n++;
		}
		return n;
	});
}

/* How many pixels of the canvas are within 40 (per channel) of the colour "#rrggbb". */
async function pixelsOf(selector, hex) {
	return page.$eval(selector, (c, hex) => {
		const want = [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
		const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
		let n = 0;
		for (let i = 0; i < d.length; i += 4)
			if (Math.abs(d[i] - want[0]) < 40 && Math.abs(d[i + 1] - want[1]) < 40 && Math.abs(d[i + 2] - want[2]) < 40) n++;
		return n;
	}, hex);
}

/* Submit a spec and wait until its job is done; its id. */
async function runJob(spec) {
	const r = await api("POST", "/v1/jobs", spec);
	assert.ok(r.status === 200 || r.status === 202, JSON.stringify(r.doc));
	for (let i = 0; i < 600; i++) {
		const s = await api("GET", "/v1/jobs/" + r.doc.id);
		if (s.doc.status === "done") return r.doc.id;
		assert.ok(!["failed", "cancelled"].includes(s.doc.status), JSON.stringify(s.doc.error));
		await new Promise((res) => setTimeout(res, 100));
	}
	throw new Error("job " + r.doc.id + " did not finish in 60 s");
}

/* The preset's spec (presets.js) with changes. */
async function presetSpec(id, changes) {
	const spec = await page.evaluate((pid) => window.GbForms.PRESETS.find((p) => p.id === pid).spec, id);
	return Object.assign(JSON.parse(JSON.stringify(spec)), changes || {});
}

async function api(method, p, body) {
	const r = await fetch(base + p, { method, headers: body ? { "Content-Type": "application/json" } : {},
		body: body ? JSON.stringify(body) : undefined });
	return { status: r.status, doc: await r.json().catch(() => null) };
}

before(async () => {
	assert.ok(fs.existsSync(GIMBAL), "no gimbal program at " + GIMBAL + " (build first, or set GIMBAL)");
	assert.ok(fs.existsSync(CHROMIUM), "no " + CHROMIUM + " (deploy/install-deps.sh --browser installs Debian's chromium)");
	tmp = fs.mkdtempSync(path.join(os.tmpdir(), "gimbal-browser-"));
	staticHost = await startStaticHost();
	otherOrigin = "http://127.0.0.1:" + staticHost.address().port;
	daemon = await startDaemon(otherOrigin);
	base = daemon.url;
	context = await chromium.launchPersistentContext(path.join(tmp, "profile"), {
		executablePath: CHROMIUM, headless: true, args: ARGS, viewport: { width: 1400, height: 1000 },
	});
	page = context.pages()[0] || await context.newPage();
	page.setDefaultTimeout(20000);
	page.on("console", (m) => {
		if (m.type() !== "error") return;
		const i = expected.findIndex((re) => re.test(m.text()));
		if (i >= 0) expected.splice(i, 1);
		else consoleErrors.push(m.text());
	});
	page.on("pageerror", (e) => consoleErrors.push("page error: " + e.message + " " + String(e.stack).split("\n").slice(1, 3).join(" ")));
	page.on("requestfailed", (r) => {
		/* a request cut short by leaving the page (an event stream, a list poll) is no failure */
		if ((r.failure() || {}).errorText !== "net::ERR_ABORTED") consoleErrors.push("request failed: " + r.url() + " " + (r.failure() || {}).errorText);
	});
});

after(async () => {
	if (context) await context.close();
	if (staticHost) staticHost.close();
	if (daemon) {
		daemon.proc.kill("SIGTERM");
		await new Promise((r) => { daemon.proc.once("exit", r); setTimeout(r, 5000); });
	}
	if (tmp) fs.rmSync(tmp, { recursive: true, force: true });
});

test("the daemon serves the dashboard at / with no console error", async () => {
	await page.goto(base + "/");
	await page.waitForSelector("#conn.ok");
	await page.waitForSelector('#fields[data-source="schema"]');
	assert.match(await page.title(), /gimbal/);
	const kinds = await page.$$eval("#kind option", (os) => os.map((o) => o.value));
	for (const k of ["simulate", "bifurcation", "lyapunov", "stability"])
		assert.ok(kinds.includes(k), "kind " + k + " in the form: " + kinds);
	const presets = await page.$$eval("#preset option", (os) => os.map((o) => o.textContent));
	for (const n of [2, 3, 4, 5, 6, 7, 8])
		assert.ok(presets.some((t) => t.startsWith("Fig. " + n)), "a preset for Fig. " + n);
	assert.deepEqual(consoleErrors, []);
});

test("each kind's form is built from the served OpenAPI document", async () => {
	const want = {
		simulate: ["Model", "Run", "Integrator", "Power spectrum"],
		bifurcation: ["Model", "Sweep", "Integrator"],
		lyapunov: ["Model", "Sweep (Figs 4, 5)", "Averaging", "Integrator"],
		stability: ["Model", "Integrator", "Chart over gamma x eta"],
		ihb: ["Model", "Periodic solution", "Guess", "Continuation", "Integrator"],
	};
	for (const [kind, ls] of Object.entries(want)) {
		await page.selectOption("#kind", kind);
		assert.deepEqual(await legends(), ls, kind + ": the fieldsets");
		await page.$$eval("#fields details.more-fields", (ds) => ds.forEach((d) => { d.open = true; }));
		for (const cb of await page.$$("#fields [data-toggle]")) await cb.check();
		await shot("form-" + kind + ".png", ".submit-panel");
	}
	/* the fields of the schema, by pointer, with its defaults as placeholders and the hints' labels */
	await page.selectOption("#kind", "simulate");
	assert.equal(await page.getAttribute("#f_model_gamma", "placeholder"), "2.7");
	assert.equal(await page.getAttribute("#f_t_end", "placeholder"), "20 T");
	assert.equal(await page.getAttribute("#f_integrator_error", "placeholder"), "1e-6");
	/* a time in forcing periods: "300 T" is sent as 300 T in tau (T = 2 pi / eta) */
	await page.fill("#f_transient", "300 T");
	await page.fill("#f_model_eta", "0.2");
	assert.equal(await page.evaluate(() => window.gimbalDashboard.formSpec().transient), 300 * 2 * Math.PI / 0.2);
	await page.fill("#f_model_eta", "");
	assert.equal(await page.evaluate(() => window.gimbalDashboard.formSpec().transient), 300 * 2 * Math.PI / 0.12);
	await page.fill("#f_transient", "");
	assert.equal(await page.getAttribute("#f_initial_1", "placeholder"), "3");
	assert.equal(await page.locator('.field[data-field="/output/max_points"]').count(), 1);
	assert.equal(await page.textContent('.field[data-field="/integrator/h"] label'), "h (rk4)");
	const methods = await page.$$eval("#f_integrator_method option", (os) => os.map((o) => o.value));
	assert.deepEqual(methods, ["", "dopri5", "dop853", "rk8pd", "rkf45", "rkck", "msadams", "msbdf", "taylor", "rk4"],
		"the union of the integrators' methods");
	assert.equal(await page.locator('#fields details.more-fields .field[data-field="/model/J11"]').count(), 1);
	await page.selectOption("#kind", "stability");
	assert.equal(await page.locator('fieldset[data-group="/chart"] fieldset[data-group="/chart/gamma"] .field[data-field="/chart/gamma/count"]').count(), 1);
	await page.selectOption("#kind", "bifurcation");
	assert.equal(await page.isChecked("#f_wrap"), true, "a boolean starts at its default");
	assert.equal(await page.locator('.field[data-field="/values"]').count(), 0, "hidden: values");
	assert.deepEqual(consoleErrors, []);
});

test("every preset fits its form: the form sends the preset's spec", async () => {
	const ids = await page.$$eval("#preset option", (os) => os.map((o) => o.value).filter((v) => v));
	for (const id of ids) {
		await page.selectOption("#preset", id);
		const [want, got, raw] = await page.evaluate((pid) => [
			window.GbForms.PRESETS.find((p) => p.id === pid).spec, window.gimbalDashboard.formSpec(),
			document.getElementById("raw-use").checked], id);
		assert.equal(raw, false, id + ": the form holds the whole spec");
		const leaves = (o, p, out) => {
			if (o !== null && typeof o === "object" && !Array.isArray(o))
				for (const [k, v] of Object.entries(o)) leaves(v, p + "/" + k, out);
			else out.push([p, o]);
			return out;
		};
		const at = (o, p) => p.split("/").slice(1).reduce((a, k) => (a == null ? undefined : a[k]), o);
		for (const [p, v] of leaves(want, "", []))
			assert.deepEqual(at(got, p), v, id + ": " + p);
	}
	await page.selectOption("#preset", "");
	/* phase portraits sampled densely enough that a 1T orbit is one closed curve (Fig. 8's
	 * old 39 samples a period joined by chords looked chaotic) */
	const sparse = await page.evaluate(() => window.GbForms.PRESETS.filter((p) => p.spec.kind === "simulate").map((p) => {
		const T = 2 * Math.PI / ((p.spec.model || {}).eta || 0.12);
		return [p.id, p.spec.output.max_points / ((p.spec.t_end - p.spec.transient) / T)];
	}).filter(([, n]) => n < 100));
	assert.deepEqual(sparse, [], "presets with fewer than 100 samples a period");
	assert.deepEqual(consoleErrors, []);
});

test("a small Fig. 2 preset runs and draws its bifurcation diagram", async () => {
	await page.selectOption("#preset", "fig2-quick");
	/* smaller still: 21 values, 20 periods of transient */
	await page.fill("#f_count", "21");
	await page.fill("#f_transient_periods", "20");
	const t0 = Date.now();
	await page.click("#submit");
	await page.waitForSelector('#result[data-ready="bifurcation"]', { state: "attached", timeout: 60000 });
	const took = (Date.now() - t0) / 1000;
	const canvas = "#result .plot-canvas";
	await page.waitForSelector(canvas);
	const ink = await inkOf(canvas);
	assert.ok(ink > 300, "the diagram's canvas has drawn points (" + ink + " coloured pixels)");
	/* the accuracy and cost blocks sit beside the plot */
	assert.match(await page.textContent("#result .block.accuracy"), /dop853/);
	assert.match(await page.textContent("#result .block.cost"), /wall_s/);
	/* the job is in the list, done */
	const row = page.locator("#jobs tr.selected .st");
	assert.match(await row.textContent(), /done/);
	const id = await page.getAttribute("#result", "data-id");
	const r = await api("GET", "/v1/jobs/" + id + "/result");
	assert.equal(r.status, 200);
	assert.equal(r.doc.values.length, 21);
	/* hover read-out: move over the plot and see a tip */
	const box = await page.locator(canvas).boundingBox();
	let tip = false;
	for (let fx = 0.1; fx < 0.95 && !tip; fx += 0.05)
		for (let fy = 0.1; fy < 0.95 && !tip; fy += 0.1) {
			await page.mouse.move(box.x + box.width * fx, box.y + box.height * fy);
			tip = await page.locator("#result .plot-tip").isVisible();
		}
	assert.ok(tip, "a hover read-out appears over the points");
	/* zoom by dragging, and back */
	const before = await inkOf(canvas);
	await page.mouse.move(box.x + box.width * 0.3, box.y + box.height * 0.3);
	await page.mouse.down();
	await page.mouse.move(box.x + box.width * 0.6, box.y + box.height * 0.7, { steps: 5 });
	await page.mouse.up();
	assert.notEqual(await inkOf(canvas), before, "dragging a rectangle zooms");
	await page.dblclick(canvas);
	await page.mouse.move(0, 0);
	/* exports: the CSV has a row per section point, the PNG is a PNG */
	const [csv] = await Promise.all([page.waitForEvent("download"),
		page.click('#result .plot-bar button:text-is("CSV")')]);
	const rows = fs.readFileSync(await csv.path(), "utf8").trim().split("\n");
	assert.match(rows[0], /^gamma,point,alpha_dot,beta,beta_dot/);
	assert.equal(rows.length - 1, r.doc.points.reduce((n, p) => n + p.length, 0));
	const [png] = await Promise.all([page.waitForEvent("download"),
		page.click('#result .plot-bar button:text-is("PNG")')]);
	assert.deepEqual([...fs.readFileSync(await png.path()).subarray(1, 4)], [0x50, 0x4e, 0x47]);
	/* the canonical spec back into the form: its values list becomes from/to/count */
	await page.click('#result button:text-is("Edit a copy")');
	assert.equal(await page.inputValue("#f_count"), "21");
	assert.equal(await page.inputValue("#f_transient_periods"), "20");
	assert.equal(await page.isChecked("#raw-use"), false);
	await shot("screenshot.png");
	console.log("# fig. 2 (small) ran and drew in %s s; %d coloured pixels", took.toFixed(1), ink);
	assert.deepEqual(consoleErrors, []);
});

test("a bad spec puts the service's error next to the field", async () => {
	await page.selectOption("#preset", "fig2-quick");
	await page.fill("#f_count", "0");
	expected.push(/422/);
	await page.click("#submit");
	const err = page.locator('.field-error[data-for="/count"]');
	await err.waitFor({ state: "visible" });
	assert.match(await err.textContent(), /count/);
	assert.equal(await page.locator('.field[data-field="/count"].invalid').count(), 1);
	/* a wrong type in a nested field */
	await page.fill("#f_count", "21");
	await page.fill("#f_model_gamma", "abc");
	expected.push(/422/);
	await page.click("#submit");
	const err2 = page.locator('.field-error[data-for="/model/gamma"]');
	await err2.waitFor({ state: "visible" });
	assert.match(await err2.textContent(), /number/);
	assert.equal(await err.isVisible(), false, "the old error is cleared");
	await shot("field-error.png");
	await page.fill("#f_model_gamma", "");
	await page.waitForTimeout(200);
	assert.deepEqual(expected, [], "each bad submit was answered 422");
	assert.deepEqual(consoleErrors, []);
});

test("a running job's progress arrives live and Cancel stops it", async () => {
	/* several seconds of RK4 (about 25 million steps), sent as JSON text */
	await page.click("#raw-box summary");
	await page.check("#raw-use");
	await page.fill("#raw", JSON.stringify({ kind: "simulate", t_end: 5000.5, integrator: { method: "rk4", h: 0.0002 } }));
	await page.click("#submit");
	await page.waitForSelector('#result .job-status:text-matches("running")');
	await page.waitForFunction(() => {
		const bar = document.querySelector("#result .bar > i");
		return bar && parseFloat(bar.style.width) > 0;
	}, null, { timeout: 30000 });
	await page.click("#result .job-tools button.danger");
	await page.waitForSelector('#result .job-status:text-matches("cancelled")', { timeout: 20000 });
	await page.uncheck("#raw-use");
	assert.deepEqual(consoleErrors, []);
});

test("the page hosted on another origin works against the service (CORS)", async () => {
	/* the link names the service's origin, new to this page: the dashboard asks first */
	const dialogs = [];
	const onDialog = (d) => { dialogs.push(d.message()); d.accept(); };
	page.on("dialog", onDialog);
	try {
		await page.goto(otherOrigin + "/index.html?api=" + encodeURIComponent(base));
		await page.waitForSelector("#conn.ok");
		assert.equal(dialogs.length, 1, "one confirmation: " + dialogs);
		assert.ok(dialogs[0].includes(new URL(base).origin), dialogs[0]);
		await page.waitForSelector("#jobs tr[data-id]");
		const kinds = await page.$$eval("#jobs tr[data-id] td.kind", (ts) => ts.map((t) => t.textContent));
		assert.ok(kinds.includes("bifurcation"), "the list came from the service: " + kinds);
		await page.selectOption("#f-kind", "bifurcation");
		await page.selectOption("#f-status", "done");
		await page.waitForFunction(() => [...document.querySelectorAll("#jobs tr[data-id] td.kind")]
			.every((t) => t.textContent === "bifurcation"));
		await page.click("#jobs tr[data-id] button");
		await page.waitForSelector('#result[data-ready="bifurcation"]', { state: "attached" });
		assert.ok(await inkOf("#result .plot-canvas") > 300);
		await shot("cross-origin.png");
		/* approved once: the next visit does not ask again */
		await page.goto(otherOrigin + "/index.html?api=" + encodeURIComponent(base));
		await page.waitForSelector("#conn.ok");
		assert.equal(dialogs.length, 1);
	} finally {
		page.off("dialog", onDialog);
	}
	assert.deepEqual(consoleErrors, []);
});

test("a link cannot send the saved token elsewhere: asked first, and never the token of another service", async () => {
	/* a listener standing in for an attacker's host: it records what reaches it */
	const seen = [];
	const trap = http.createServer((req, res) => {
		seen.push({ url: req.url, auth: req.headers.authorization || null });
		res.writeHead(503, { "Access-Control-Allow-Origin": "*", "Access-Control-Allow-Headers": "*" });
		res.end();
	});
	await new Promise((r) => trap.listen(0, "127.0.0.1", r));
	const trapUrl = "http://127.0.0.1:" + trap.address().port;
	const dialogs = [];
	let answer = false;
	const onDialog = (d) => { dialogs.push(d.message()); if (answer) d.accept(); else d.dismiss(); };
	page.on("dialog", onDialog);
	/* the trap answers 503 and drops streams: the page reports it, which is expected here */
	const before = consoleErrors.length;
	try {
		await page.goto(base + "/");
		await page.evaluate((o) => localStorage.setItem("gimbal.token@" + o, "s3cret-token"), new URL(base).origin);
		/* declined: the page stays on its own service and the link's ?api= is dropped */
		await page.goto(base + "/?api=" + encodeURIComponent(trapUrl) + "&token=from-the-link");
		await page.waitForSelector("#conn.ok");
		assert.equal(dialogs.length, 1, "asked before connecting: " + dialogs);
		assert.ok(dialogs[0].includes(trapUrl), dialogs[0]);
		assert.equal(new URL(page.url()).search, "", "?api= and ?token= left the address");
		assert.equal(await page.inputValue("#api-token"), "s3cret-token");
		assert.deepEqual(seen, [], "nothing reached the other listener");
		/* accepted: requests go there, but never with this service's token nor the link's */
		answer = true;
		await page.goto(base + "/?api=" + encodeURIComponent(trapUrl) + "&token=from-the-link");
		await page.waitForFunction(() => document.querySelector("#conn").textContent !== "");
		await page.waitForTimeout(300);
		assert.equal(dialogs.length, 2);
		assert.ok(seen.length > 0, "the page did connect once allowed");
		assert.deepEqual(seen.filter((x) => x.auth !== null), [], "no token was sent: " + JSON.stringify(seen));
		assert.equal(await page.inputValue("#api-token"), "");
	} finally {
		page.off("dialog", onDialog);
		trap.close();
		await page.evaluate(() => { localStorage.removeItem("gimbal.api"); localStorage.clear(); });
		consoleErrors.splice(before);
	}
});

test("the form follows the served schema: a property added appears, one removed disappears", async () => {
	await page.route("**/v1/openapi.json", async (route) => {
		const res = await route.fetch();
		const doc = await res.json();
		const props = doc.components.schemas.SimulateSpec.properties;
		delete props.transient;
		props.probe_rate = { type: "number", default: 0.25, description: "A member only this test's schema has.",
			"x-gimbal-form": { group: "Probe", label: "probe rate", hint: "test only" } };
		props.output.properties.spectrum.properties.window = { type: "string", enum: ["hann", "flat"] };
		doc.components.schemas.Kind.enum.push("probe");   /* a kind with no spec schema (made up) */
		await route.fulfill({ response: res, json: doc });
	});
	try {
		await page.goto(base + "/");
		await page.waitForSelector('#fields[data-source="schema"]');
		await page.selectOption("#kind", "simulate");
		assert.deepEqual(await legends(), ["Model", "Run", "Integrator", "Power spectrum", "Probe"]);
		const row = page.locator('.field[data-field="/probe_rate"]');
		assert.equal(await row.count(), 1, "the new property is a field at its pointer");
		assert.equal(await row.locator("label").textContent(), "probe rate");
		assert.equal(await row.locator(".hint").textContent(), "test only");
		assert.equal(await row.evaluate((e) => e.closest("fieldset").querySelector("legend").textContent), "Probe");
		assert.equal(await page.getAttribute("#f_probe_rate", "placeholder"), "0.25");
		assert.equal(await page.locator('.field[data-field="/transient"]').count(), 0, "the removed property has no field");
		assert.deepEqual(await page.$$eval("#f_output_spectrum_window option", (os) => os.map((o) => o.value)), ["", "hann", "flat"]);
		await page.fill("#f_probe_rate", "0.5");
		await page.check("#f_output_spectrum");
		await page.selectOption("#f_output_spectrum_window", "flat");
		const spec = await page.evaluate(() => window.gimbalDashboard.formSpec());
		assert.equal(spec.probe_rate, 0.5);
		assert.equal(spec.output.spectrum.window, "flat");
		assert.equal("transient" in spec, false);
		/* this service does not know the member: its problem lands next to the new field */
		expected.push(/422/);
		await page.click("#submit");
		const err = page.locator('.field-error[data-for="/probe_rate"]');
		await err.waitFor({ state: "visible" });
		assert.match(await err.textContent(), /probe_rate/);
		await shot("form-from-schema.png", ".submit-panel");
		/* a kind the document names without a spec schema is written as JSON */
		await page.selectOption("#kind", "probe");
		assert.match(await page.textContent("#fields .note"), /No form for 'probe'/);
		assert.equal(await page.isChecked("#raw-use"), true);
		/* a preset with a member the form no longer has goes to the JSON text */
		await page.selectOption("#preset", "fig6a");
		assert.equal(await page.isChecked("#raw-use"), true);
		assert.match(await page.textContent("#submit-status"), /\/transient/);
	} finally {
		await page.unroute("**/v1/openapi.json");
	}
	assert.deepEqual(expected, []);
	assert.deepEqual(consoleErrors, []);
});

test("without the OpenAPI document the page falls back to the JSON text", async () => {
	await page.route("**/v1/openapi.json", (route) => route.fulfill({ status: 503, contentType: "application/json",
		body: JSON.stringify({ title: "Service Unavailable", status: 503 }) }));
	try {
		expected.push(/503/);
		await page.goto(base + "/");
		await page.waitForSelector('#fields[data-source="none"]');
		assert.match(await page.textContent("#fields .note"), /OpenAPI document .* could not be read \(HTTP 503\)/);
		assert.equal(await page.isChecked("#raw-use"), true);
		assert.equal(await page.getAttribute("#raw-box", "open"), "");
		/* the JSON text still submits */
		await page.fill("#raw", JSON.stringify({ kind: "stability" }));
		await page.click("#submit");
		await page.waitForSelector('#result[data-ready="stability"]', { state: "attached", timeout: 60000 });
		await shot("form-fallback.png", ".submit-panel");
	} finally {
		await page.unroute("**/v1/openapi.json");
	}
	assert.deepEqual(expected, []);
	assert.deepEqual(consoleErrors, []);
});

test("Figs 2 and 3 follow R+ and R-, and both branches are drawn in one overlay", async () => {
	await page.goto(base + "/");
	await page.waitForSelector('#fields[data-source="schema"]');
	/* the presets at 7 values (step 0.1): R+ and R- coexist on gamma 2.896..3.078
	 * (tests/figures/REPORT.md), so at 2.9 and 3.0 Fig. 2 winds +1 and Fig. 3 -1 */
	const plus = await runJob(await presetSpec("fig2", { count: 7 }));
	const minus = await runJob(await presetSpec("fig3", { count: 7 }));
	const rp = (await api("GET", "/v1/jobs/" + plus + "/result")).doc;
	const rm = (await api("GET", "/v1/jobs/" + minus + "/result")).doc;
	for (const g of [2.9, 3.0]) {
		const i = rp.values.findIndex((v) => Math.abs(v - g) < 1e-9), j = rm.values.findIndex((v) => Math.abs(v - g) < 1e-9);
		assert.ok(Math.abs(rp.winding[i] - 1) < 1e-6, "Fig. 2 at " + g + ": winding " + rp.winding[i]);
		assert.ok(Math.abs(rm.winding[j] + 1) < 1e-6, "Fig. 3 at " + g + ": winding " + rm.winding[j]);
		assert.ok(Math.abs(rp.points[i][0][1] - rm.points[j][0][1]) > 0.3, "different section points at " + g);
	}
	/* tick both in the list and overlay them */
	await page.evaluate(() => window.gimbalDashboard.refreshList());
	for (const id of [plus, minus]) await page.check('#jobs tr[data-id="' + id + '"] input.tick');
	assert.match(await page.textContent('#jobs tr[data-id="' + plus + '"] td.params'), /gamma 2\.5\.\.3\.1 x7, follow, from \(1, 3, 0\)/);
	await page.click("#overlay");
	await page.waitForSelector('#result[data-ready="overlay"]', { state: "attached" });
	assert.equal(await page.getAttribute("#result", "data-overlay"), "2");
	const canvas = "#result .plot-canvas";
	const blue = await pixelsOf(canvas, "#0b3d91"), red = await pixelsOf(canvas, "#cf222e");
	assert.ok(blue > 40 && red > 40, "both jobs' points drawn, in their colours (" + blue + " and " + red + " pixels)");
	assert.deepEqual(await page.$$eval("#result .plot-legend span", (s) => s.map((x) => x.textContent)).then((a) => a.slice(0, 2)),
		["bifurcation " + plus.slice(0, 6), "bifurcation " + minus.slice(0, 6)]);
	await shot("overlay-branches.png", "#result");
	/* the view of the presets submits both jobs (here the small ones are not the view's:
	 * only the page's view list is checked) */
	const views = await page.$$eval("#view option", (os) => os.map((o) => o.value));
	assert.ok(views.includes("figs23"), "a view with both branches: " + views);
	assert.deepEqual(consoleErrors, []);
});

test("an IHB branch diagram (Fig. 11): stable and unstable styled apart, folds and doublings labelled", async () => {
	const id = await runJob(await presetSpec("fig11"));
	await page.evaluate((i) => window.gimbalDashboard.openJob(i), id);
	await page.waitForSelector('#result[data-ready="ihb"]', { state: "attached" });
	const res = (await api("GET", "/v1/jobs/" + id + "/result")).doc;
	const got = await page.evaluate(() => {
		const p = window.gimbalDashboard.state.plots.find((q) => q.kind === "branches");
		return p.series.map((s) => ({ kind: s.kind, name: s.name, dash: s.dash || null, x: s.kind === "marks" ? Array.from(s.x) : null,
			text: s.text ? Array.from(s.text) : null, n: s.x.length }));
	});
	const lines = got.filter((s) => s.kind === "line");
	assert.ok(lines.some((s) => s.dash === null && s.n > 10), "a stable (solid) part");
	assert.ok(lines.some((s) => Array.isArray(s.dash) && s.n > 10), "an unstable (dashed) part");
	for (const q of [1, 2, 4]) assert.ok(lines.some((s) => s.name.startsWith(q + "T ")), "the " + q + "T branch in the legend");
	const marks = got.find((s) => s.kind === "marks");
	assert.deepEqual(marks.x, res.bifurcations.map((b) => b.parameter), "one mark per bifurcation, at its parameter");
	assert.ok(marks.text.some((t) => /^fold 2\.864/.test(t)), "the fold labelled: " + marks.text);
	assert.ok(marks.text.some((t) => /^PD 3\.054/.test(t)), "the first doubling labelled: " + marks.text);
	assert.equal(await page.locator("#result table.bifurcations tr").count(), res.bifurcations.length + 1);
	assert.ok(await inkOf("#result .plot-canvas >> nth=0") > 300);
	await shot("fig11-branches.png", "#result");
	assert.deepEqual(consoleErrors, []);
});

test("exports: SVG with the legend and parameters, PNG at twice the pixels", async () => {
	/* the overlay of the previous tests' jobs is not needed: open the Fig. 11 job again */
	const plot = "#result .plot >> nth=0";
	const [svg] = await Promise.all([page.waitForEvent("download"), page.click(plot + ' >> .plot-bar button:text-is("SVG")')]);
	const text = fs.readFileSync(await svg.path(), "utf8");
	assert.match(text, /^<\?xml[^>]*>\s*<svg xmlns="http:\/\/www\.w3\.org\/2000\/svg"/);
	assert.ok((text.match(/<path /g) || []).length > 10, "vector paths");
	assert.match(text, /stroke-dasharray/, "the unstable parts dashed in the SVG too");
	assert.match(text, />1T stable</, "the legend in the picture");
	assert.match(text, />gimbal ihb job [0-9a-f]{12}: gamma 2\.95, q 1, shooting/, "the parameters in the picture");
	assert.match(text, /units: tau = omega_n t/);
	assert.match(text, />gamma \[g0\]</, "units on the axis");
	fs.writeFileSync(path.join(ARTIFACTS, "fig11-branches.svg"), text);
	const [png] = await Promise.all([page.waitForEvent("download"), page.click(plot + ' >> .plot-bar button:text-is("PNG")')]);
	const b = fs.readFileSync(await png.path());
	assert.deepEqual([...b.subarray(1, 4)], [0x50, 0x4e, 0x47]);
	const cssW = await page.$eval("#result .plot-canvas", (c) => c.clientWidth);
	assert.equal(b.readUInt32BE(16), 2 * cssW, "twice the CSS width");
	const cssH = await page.$eval("#result .plot-canvas", (c) => c.clientHeight);
	assert.ok(b.readUInt32BE(20) > 2 * cssH, "taller than 2x the plot: the legend and parameters under it");
	assert.deepEqual(consoleErrors, []);
});

test("long plot titles are wrapped or shrunk to the plot's width, never clipped", async () => {
	/* a plot 566 px wide (the figures' screenshots), with titles longer than that: a
	 * sentence (wrapped at spaces), and one word wider than the plot (cut into pieces) */
	const long = "Largest Lyapunov exponent against gain (delayed_feedback; bars: +- error) over the scan of every strategy parameter";
	const word = "x".repeat(140);
	const out = await page.evaluate(([titles]) => titles.map((title) => {
		const holder = document.createElement("div");
		holder.style.cssText = "width: 566px; position: absolute; left: 0; top: 0";
		document.body.append(holder);
		const p = new window.GbPlot.Plot(holder, { title, xlabel: "gain", ylabel: "lambda" });
		p.add({ name: "a", kind: "line", x: [0, 1], y: [0, 1] });
		p.draw();
		const F = p.frame();
		const r = { w: p.cssW, T: F.T, lh: F.title.lh, font: F.title.font, boxes: p.titleBoxes };
		holder.remove();
		return r;
	}), [[long, word]]);
	for (const [k, r] of out.entries()) {
		assert.ok(r.boxes.length >= 2, "wrapped: " + JSON.stringify(r.boxes));
		for (const b of r.boxes)
			assert.ok(b.x0 >= 0 && b.x1 <= r.w, "inside the " + r.w + " px: " + JSON.stringify(b));
		const last = r.boxes[r.boxes.length - 1];
		assert.ok(last.y + r.lh <= r.T, "the plot area starts below the title's last line");
		assert.equal(r.boxes.map((b) => b.text).join(k === 0 ? " " : ""), k === 0 ? long : word, "nothing of the title lost");
	}
	/* and every plot drawn so far keeps its title inside its canvas */
	const bad = await page.evaluate(() => window.gimbalDashboard.state.plots
		.filter((p) => p.cssW && (p.titleBoxes || []).some((b) => b.x0 < 0 || b.x1 > p.cssW))
		.map((p) => p.opts.title));
	assert.deepEqual(bad, []);
	assert.deepEqual(consoleErrors, []);
});

test("a click on a diagram opens a simulate job at that parameter value", async () => {
	const id = await runJob(await presetSpec("fig2-quick", { count: 21, transient_periods: 20 }));
	await page.evaluate((i) => window.gimbalDashboard.openJob(i), id);
	await page.waitForSelector('#result[data-ready="bifurcation"]', { state: "attached" });
	const res = (await api("GET", "/v1/jobs/" + id + "/result")).doc;
	const canvas = page.locator("#result .plot-canvas").first();
	const box = await canvas.boundingBox();
	/* the x pixel of a computed value (on R+) from the plot's own frame */
	const k = res.values.findIndex((v) => v > 2.97), g = res.values[k];
	const px = await page.evaluate((x) => {
		const p = window.gimbalDashboard.state.plots.find((q) => q.kind === "bif");
		return p.frame().px(x);
	}, g);
	await page.mouse.click(box.x + px + 1, box.y + box.height / 2);
	await page.waitForSelector("#result .plot-pick:not([hidden])");
	assert.match(await page.textContent("#result .plot-pick"), new RegExp("gamma = " + String(Number(g.toPrecision(5))).replace(".", "\\.") + " "));
	await page.click('#result .plot-pick button:text-is("Simulate here")');
	await page.waitForSelector('#result[data-ready="simulate"]', { state: "attached", timeout: 60000 });
	const sim = await api("GET", "/v1/jobs/" + (await page.getAttribute("#result", "data-id")));
	assert.equal(sim.doc.kind, "simulate");
	assert.equal(sim.doc.spec.model.gamma, g);
	const last = res.points[k][res.points[k].length - 1];
	sim.doc.spec.initial.forEach((x, j) => assert.ok(Math.abs(x - last[j]) < 1e-9, "starts from the diagram's state at " + g));
	/* and the Poincaré map is drawn on its own */
	assert.ok(await page.evaluate(() => window.gimbalDashboard.state.plots.some((p) => p.kind === "pmap")));
	assert.deepEqual(consoleErrors, []);
});

test("a sweep's progress is drawn while it runs", async () => {
	const r = await api("POST", "/v1/jobs", { kind: "bifurcation", parameter: "gamma", from: 2.5, to: 3.1, count: 301, mode: "follow",
		initial: [1, 3, 0], transient_periods: 300, sample_periods: 64 });
	await page.evaluate((i) => window.gimbalDashboard.openJob(i), r.doc.id);
	await page.waitForFunction(() => {
		const bar = document.querySelector("#result .bar > i");
		return bar && parseFloat(bar.style.width) > 0;
	}, null, { timeout: 30000 });
	const widths = [];
	for (let k = 0; k < 5; k++) {
		widths.push(await page.$eval("#result .bar > i", (i) => parseFloat(i.style.width)));
		await page.waitForTimeout(250);
	}
	for (let k = 1; k < widths.length; k++) assert.ok(widths[k] >= widths[k - 1], "never backwards: " + widths);
	/* the finished values are drawn before the job is done (GET /partial), and grow */
	await page.waitForFunction(() => Number(document.querySelector("#result").dataset.live || 0) >= 3, null, { timeout: 30000 });
	const first = await page.$eval("#result", (b) => Number(b.dataset.live));
	const st = await api("GET", "/v1/jobs/" + r.doc.id);
	assert.equal(st.doc.status, "running", "drawn while running");
	assert.ok(await inkOf("#result .live canvas") > 50, "the growing diagram has points drawn");
	await page.waitForFunction((n) => Number(document.querySelector("#result").dataset.live || 0) > n, first, { timeout: 30000 });
	assert.match(await page.textContent("#result .job-status"), /sweep at gamma \d/, "the stage and value of the events");
	await shot("sweep-progress.png", "#result");
	await api("DELETE", "/v1/jobs/" + r.doc.id);
	await page.waitForSelector('#result .job-status:text-matches("cancelled")', { timeout: 20000 });
	assert.deepEqual(consoleErrors, []);
});

test("control (issue 13): a delayed feedback run's plots and judgement, and an exponent scan", async () => {
	const kinds = await page.$$eval("#kind option", (os) => os.map((o) => o.value));
	assert.ok(kinds.includes("control"), "the control kind in the form: " + kinds);
	/* every control preset submits from the form: its strategy as the preset has it (a
	 * union's boxes are sent only off their default: dither's "averaged" is not, section
	 * 12's "sampled": true is, as is section 13's law) */
	const formSpecs = {};
	for (const pid of ["ctl-fig18", "ctl-sec10", "ctl-sec12", "ctl-sec13", "ctl-sec13-rates"]) {
		await page.selectOption("#preset", pid);
		const spec = await page.evaluate(() => window.gimbalDashboard.formSpec());
		const want = (await presetSpec(pid)).strategy;
		assert.ok(!("averaged" in spec.strategy), pid + ": " + JSON.stringify(spec.strategy));
		for (const [k, v] of Object.entries(want)) assert.deepEqual(spec.strategy[k], v, pid + ": strategy." + k + " from the form");
		const r = await api("POST", "/v1/jobs", spec);
		assert.ok(r.status === 200 || r.status === 202, pid + ": " + JSON.stringify(r.doc));
		await api("DELETE", "/v1/jobs/" + r.doc.id);
		formSpecs[pid] = spec;
	}
	assert.equal(formSpecs["ctl-sec12"].strategy.sampled, true, "section 12's form sends the sampled law");
	/* a box of one member left ticked is not sent to another: section 12's preset, then
	 * the strategy switched to dither, sends no `sampled` (the service would refuse it) */
	{
		await page.selectOption("#preset", "ctl-sec12");
		await page.selectOption("#f_strategy_type", "dither");
		const spec = await page.evaluate(() => window.gimbalDashboard.formSpec());
		assert.equal(spec.strategy.type, "dither");
		assert.ok(!("sampled" in spec.strategy) && !("x_s" in spec.strategy), JSON.stringify(spec.strategy));
		const r = await api("POST", "/v1/jobs", spec);
		assert.ok(r.status === 200 || r.status === 202, "the switched form's spec is taken: " + JSON.stringify(r.doc));
		await api("DELETE", "/v1/jobs/" + r.doc.id);
	}
	/* section 12's preset as the form sends it runs to a settled mu: the sampled law on
	 * gamma toward beta_dot(nT) = 0.2557, the R+ 1T orbit's at gamma 3 (read to 4 digits,
	 * so mu* = 3 to 1e-5; measured 2.9999993), mu's drift over the last period below 1e-9
	 * (measured 1.3e-12), the controlled exponent negative beyond twice its error */
	{
		const aid = await runJob(formSpecs["ctl-sec12"]);
		const ar = (await api("GET", "/v1/jobs/" + aid + "/result")).doc;
		assert.ok(Math.abs(ar.parameter.mu_star - 3) < 1e-5, "mu* = 3: " + ar.parameter.mu_star);
		assert.ok(Math.abs(ar.parameter.mu_drift) < 1e-9, "mu settled: drift " + ar.parameter.mu_drift);
		assert.ok(ar.controlled.exponent + 2 * ar.controlled.exponent_error < 0, "exponent negative: " + ar.controlled.exponent);
		assert.equal(ar.judgement.controlled, true, ar.judgement.reason);
	}
	/* section 13's presets: the plain relay controls (|e| within delta, silent at the end);
	 * the paper's law holds |e| within delta with a null exponent and its reason */
	for (const pid of ["ctl-sec13", "ctl-sec13-rates"]) {
		const bid = await runJob(formSpecs[pid]);
		const br = (await api("GET", "/v1/jobs/" + bid + "/result")).doc;
		const delta = formSpecs[pid].strategy.threshold;
		assert.ok(br.e_max_last <= delta * (1 + 1e-5), pid + ": |e| within delta: " + br.e_max_last);
		if (pid === "ctl-sec13") {
			assert.equal(br.judgement.controlled, true, br.judgement.reason);
		} else {
			assert.equal(br.controlled.exponent, null);
			assert.match(br.controlled.exponent_why, /neutral delay equation/);
		}
	}
	/* section 11's preset, shorter: K = 0.05 on beta_dot at gamma 3.077 (R+, chaotic) */
	const id = await runJob(await presetSpec("ctl-sec11", { periods: 60, transient_periods: 30 }));
	await page.evaluate((i) => window.gimbalDashboard.openJob(i), id);
	await page.waitForSelector('#result[data-ready="control"]', { state: "attached" });
	const res = (await api("GET", "/v1/jobs/" + id + "/result")).doc;
	const kindsOf = await page.evaluate(() => window.gimbalDashboard.state.plots.map((p) => [p.kind, p.series.map((s) => s.name)]));
	const hist = kindsOf.find(([k]) => k === "control-history");
	assert.ok(hist && hist[1].includes("uncontrolled") && hist[1].includes("controlled"), "both runs overlaid: " + JSON.stringify(kindsOf));
	const eff = kindsOf.find(([k]) => k === "control-effort");
	assert.ok(eff, "the effort over time");
	const rms = res.effort.per_period.rms;
	assert.ok(rms[rms.length - 1] < rms[0], "the effort falls: " + rms[0] + " -> " + rms[rms.length - 1]);
	assert.match(await page.textContent("#result .judgement .verdict"), res.judgement.controlled ? /^controlled/ : /not controlled|infeasible/);
	assert.match(await page.textContent("#result table.control-exponents"), /uncontrolled/);
	await shot("control-delayed-feedback.png", "#result");
	/* Fig. 18's scan, small: 5 torque values */
	const sid = await runJob(await presetSpec("ctl-fig18", { periods: 100, transient_periods: 30,
		scan: { parameter: "value", from: 0, to: 0.008, count: 5 } }));
	await page.evaluate((i) => window.gimbalDashboard.openJob(i), sid);
	await page.waitForSelector('#result[data-ready="control"]', { state: "attached" });
	const sres = (await api("GET", "/v1/jobs/" + sid + "/result")).doc;
	const scan = await page.evaluate(() => {
		const p = window.gimbalDashboard.state.plots.find((q) => q.kind === "control-scan");
		return p && p.series.map((s) => ({ kind: s.kind, n: s.x.length, y: Array.from(s.y) }));
	});
	assert.ok(scan, "an exponent-against-parameter plot");
	const line = scan.find((s) => s.kind === "line" && s.n === 5);
	assert.deepEqual(line.y, sres.scan.exponent, "the scan's exponents drawn");
	assert.ok(scan.some((s) => s.kind === "errors"), "with error bars");
	await shot("control-scan.png", "#result");
	assert.deepEqual(consoleErrors, []);
});

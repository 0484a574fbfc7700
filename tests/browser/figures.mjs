/*
 * figures.mjs: screenshots of each figure of the paper the dashboard draws, at the
 * presets' full size, into tests/browser/screenshots/ (committed: what a user sees).
 * Not part of the browser test (a few minutes of computing); run it after changing a
 * preset or a plot:
 *
 *   node tests/browser/figures.mjs [path/to/gimbal]     (default build/release/gimbal)
 *
 * Each figure is a preset (run from the form, as a user would) or a view (several jobs
 * in one overlay); `plots` picks the plots of the result that make the figure (0-based,
 * in the page's order), the others are hidden for the picture.
 */
import { spawn } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, "../..");
const GIMBAL = path.resolve(root, process.argv[2] || "build/release/gimbal");
const OUT = path.join(here, "screenshots");
const ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
	"--disable-background-networking", "--disable-component-update", "--disable-sync"];

const FIGURES = [
	{ name: "fig02-bifurcation-Rplus", preset: "fig2", plots: [0] },
	{ name: "fig03-bifurcation-Rminus", preset: "fig3", plots: [0] },
	{ name: "fig02-03-both-branches", view: "figs23", plots: [0] },
	{ name: "fig04-lyapunov-Rplus", preset: "fig4", plots: [0] },
	{ name: "fig05-lyapunov-Rminus", preset: "fig5", plots: [0] },
	{ name: "fig04-05-largest-exponent-both", view: "figs45", plots: [0] },
	{ name: "fig06a-1T", preset: "fig6a", plots: [1] },
	{ name: "fig06b-2T", preset: "fig6b", plots: [1] },
	{ name: "fig06c-4T", preset: "fig6c", plots: [1] },
	{ name: "fig06d-chaos", preset: "fig6d", plots: [1] },
	{ name: "fig07a-1T", preset: "fig7a", plots: [1] },
	{ name: "fig07b-2T", preset: "fig7b", plots: [1] },
	{ name: "fig07c-4T", preset: "fig7c", plots: [1] },
	{ name: "fig07d-chaos", preset: "fig7d", plots: [1] },
	{ name: "fig08-history-spectrum", preset: "fig8", plots: [0, 3] },
	{ name: "fig08-phase-portrait", preset: "fig8", plots: [1] },
	{ name: "fig09a-ihb-on-integration", view: "fig9a-on-6a", plots: [0] },
	{ name: "fig09b-ihb-on-integration", view: "fig9b-on-6b", plots: [0] },
	{ name: "fig09c-ihb-4T", preset: "fig9c", plots: [1] },
	{ name: "fig10a-ihb-on-integration", view: "fig10a-on-7a", plots: [0] },
	{ name: "fig10b-ihb-on-integration", view: "fig10b-on-7b", plots: [0] },
	{ name: "fig10c-ihb-4T", preset: "fig10c", plots: [1] },
	{ name: "fig11-branches-Rplus", preset: "fig11", plots: [0] },
	{ name: "fig12-branches-Rminus", preset: "fig12", plots: [0] },
	{ name: "fig11-on-fig02", view: "fig11-on-2", plots: [0] },
	{ name: "fig12-on-fig03", view: "fig12-on-3", plots: [0] },
	{ name: "section3-stability-chart", preset: "stab", plots: [0] },
	{ name: "fig18-constant-torque-chaotic-2.822", preset: "fig18-chaos", plots: [1] },
	{ name: "fig18a-constant-torque-2.91", preset: "fig18a", plots: [1] },
	{ name: "fig18b-constant-torque-3.1", preset: "fig18b", plots: [1] },
	{ name: "fig19a-periodic-torque-chaotic-2.822", preset: "fig19a-chaos", plots: [1] },
	{ name: "fig19a-periodic-torque-2.91", preset: "fig19a", plots: [1] },
	{ name: "fig19b-periodic-torque-chaotic-3.077", preset: "fig19b-chaos", plots: [1] },
	{ name: "fig19b-periodic-torque-3.03", preset: "fig19b", plots: [1] },
	{ name: "control-fig18-constant-torque-scan", preset: "ctl-fig18", plots: [0] },
	{ name: "control-fig19a-periodic-torque-scan", preset: "ctl-fig19a", plots: [0] },
	{ name: "control-fig19b-periodic-torque-scan", preset: "ctl-fig19b", plots: [0] },
	{ name: "control-sec8-constant-torque", preset: "ctl-sec8", plots: [0, 3] },
	{ name: "control-sec9-periodic-torque", preset: "ctl-sec9", plots: [0, 3] },
	{ name: "control-sec10-dither", preset: "ctl-sec10", plots: [0, 1] },
	{ name: "control-sec11-delayed-feedback", preset: "ctl-sec11", plots: [0, 3] },
	{ name: "control-sec11-gain-scan", preset: "ctl-sec11-scan", plots: [0, 1] },
	{ name: "control-sec12-adaptive", preset: "ctl-sec12", plots: [0, 4] },
	{ name: "control-sec13-bang-bang", preset: "ctl-sec13", plots: [0, 4] },
	{ name: "control-sec13-bang-bang-rates", preset: "ctl-sec13-rates", plots: [0, 4] },
];

function startDaemon(tmp, db) {
	return new Promise((resolve, reject) => {
		const p = spawn(GIMBAL, ["serve", "--port", "0", "--db", db || path.join(tmp, "gimbal.db"), "--workers", "2"],
			{ stdio: ["ignore", "pipe", "pipe"] });
		let out = "";
		p.stdout.on("data", (d) => {
			out += d;
			const m = /gimbal: listening on (http:\/\/\S+)/.exec(out);
			if (m) resolve({ proc: p, url: m[1].replace(/\/$/, "") });
		});
		p.on("exit", (code) => reject(new Error("gimbal exited " + code)));
	});
}

const only = process.env.GB_FIGURES ? new RegExp(process.env.GB_FIGURES) : null;
/* GB_FIGURES_DB: a store to keep (a second run answers from its cache) */
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), "gimbal-figures-"));
const daemon = await startDaemon(tmp, process.env.GB_FIGURES_DB);
const browser = await chromium.launch({ executablePath: process.env.GB_CHROMIUM || "/usr/bin/chromium", headless: true, args: ARGS });
const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
page.setDefaultTimeout(600000);
page.on("pageerror", (e) => console.error("page error: " + e.message));
fs.mkdirSync(OUT, { recursive: true });
try {
	await page.goto(daemon.url + "/");
	await page.waitForSelector('#fields[data-source="schema"]');
	for (const f of FIGURES) {
		if (only && !only.test(f.name)) continue;
		const t0 = Date.now();
		/* the next data-ready is this figure's (openJob and the overlay set it when drawn) */
		await page.evaluate(() => { const r = document.getElementById("result"); delete r.dataset.ready; r.replaceChildren(); });
		if (f.preset) {
			await page.selectOption("#preset", f.preset);
			await page.click("#submit");
			const kind = await page.evaluate((id) => window.GbForms.PRESETS.find((p) => p.id === id).spec.kind, f.preset);
			await page.waitForSelector('#result[data-ready="' + kind + '"]', { state: "attached" });
		} else {
			await page.selectOption("#view", f.view);
			await page.click("#view-run");
			await page.waitForSelector('#result[data-ready="overlay"]', { state: "attached" });
		}
		/* hide what is not the figure, then picture the plots left */
		await page.evaluate((keep) => {
			document.querySelectorAll("#result .plot-holder").forEach((h, i) => { h.style.display = keep.includes(i) ? "" : "none"; });
			document.querySelectorAll("#result .plots > .block, #result .plot-controls").forEach((b) => { b.style.display = "none"; });
			const main = document.querySelector("#result .plots");
			if (main) main.style.alignSelf = "start";     /* not stretched to the side column */
		}, f.plots);
		await page.waitForTimeout(300);
		await page.locator("#result .plots").screenshot({ path: path.join(OUT, f.name + ".png"), timeout: 20000 });
		console.log("%s: %s s", f.name, ((Date.now() - t0) / 1000).toFixed(1));
	}
} finally {
	await browser.close();
	daemon.proc.kill("SIGTERM");
	fs.rmSync(tmp, { recursive: true, force: true });
}

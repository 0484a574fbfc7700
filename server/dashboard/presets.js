/*
 * presets.js: presets that reproduce the paper's figures, as job specs. The form of each
 * kind is not written here: forms.js builds it from the service's OpenAPI document.
 */
(function (global) {
	"use strict";

	const T = 2 * Math.PI / 0.12;       /* the forcing period for the paper's eta */
	const dop = (rtol) => ({ method: "dop853", rtol, atol: Number((rtol / 100).toPrecision(6)) });
	/* A simulate run on an attractor: 300 periods dropped, n periods kept. */
	const portrait = (gamma, x0, n) => ({
		kind: "simulate", model: { gamma }, initial: x0, transient: 300 * T, t_end: (300 + n) * T,
		integrator: dop(1e-9), output: { max_points: 200 * n },
	});
	/* States on each rotating attractor (section points of the follow-mode branches). */
	const RPLUS = [0.048136916199, 0.183213636404, 0.133947413728];
	const RMINUS = [-0.025422445442, -0.203854887925, -0.142379956646];

	/* Chaotic starts of the project's own scans (contract of issue 13, REPORT.md). */
	const O_START = [0.12065719425, 0.371906306461, 0.284287959965];     /* gamma 2.822, set O */
	const R_CHAOS = [0.085788274472, 0.295258439767, 0.221746301068];    /* gamma 3.077, R+ */
	/* A Lyapunov sweep over a torque parameter: 51 values, each from x0 (fixed mode). */
	const torqueSweep = (gamma, x0, torque, parameter, from, to) => ({
		kind: "lyapunov", model: { gamma, torque }, initial: x0, transient_periods: 100, periods: 300,
		sweep: { parameter, mode: "fixed", from, to, count: 51 } });

	/* The report's continuation specs (tests/figures/specs/ihbcont_*.json), as they are. */
	const CONT_PLUS = { kind: "ihb", method: "shooting", model: { gamma: 2.95 }, q: 1, max_points: 2,
		initial: [0.138368065702, 0.428467378894, 0.33282589323], continuation: { from: 2.86, to: 3.1, max_period: 4 } };
	const CONT_MINUS = { kind: "ihb", method: "shooting", model: { gamma: 2.95 }, q: 1, max_points: 2,
		initial: [-0.02624247587, -0.440256497296, -0.31429401542], continuation: { from: 2.86, to: 3.1, max_period: 4 } };

	const PRESETS = [
		{ id: "fig2", label: "Fig. 2: bifurcation diagram, one attractor",
			note: "gamma 2.5..3.1 followed from (1, 3, 0); 201 values x 64 section points (about 20 s).",
			spec: { kind: "bifurcation", parameter: "gamma", from: 2.5, to: 3.1, count: 201, mode: "follow",
				initial: [1, 3, 0], transient_periods: 200, sample_periods: 64 } },
		{ id: "fig2-quick", label: "Fig. 2, quick (31 values, short transients)",
			note: "A small version of Fig. 2 that takes a second or two.",
			spec: { kind: "bifurcation", parameter: "gamma", from: 2.5, to: 3.1, count: 31, mode: "follow",
				initial: [1, 3, 0], transient_periods: 40, sample_periods: 32 } },
		{ id: "fig3", label: "Fig. 3: bifurcation diagram, the other attractor (R-)",
			note: "The second rotating attractor R- (winding -1) exists on gamma 2.896..3.100 only (tests/figures/REPORT.md): the sweep follows it down from 3.1, started on it, and falls onto R+ below 2.896, then onto the tumbling set. A sweep up from gamma 2.5 cannot reach R- (it lands on R+, as Fig. 2's does).",
			spec: { kind: "bifurcation", parameter: "gamma", from: 3.1, to: 2.5, count: 201, mode: "follow",
				initial: RMINUS, transient_periods: 200, sample_periods: 64 } },
		{ id: "fig4", label: "Fig. 4: Lyapunov exponents, attractor of Fig. 2",
			note: "The three exponents over gamma 2.5..3.1 (61 values, follow mode from (1, 3, 0)).",
			spec: { kind: "lyapunov", initial: [1, 3, 0], transient_periods: 100, periods: 300,
				sweep: { parameter: "gamma", from: 2.5, to: 3.1, count: 61, mode: "follow" } } },
		{ id: "fig5", label: "Fig. 5: Lyapunov exponents, attractor of Fig. 3 (R-)",
			note: "Followed down from gamma 3.1 on R-, as Fig. 3 (R- exists on 2.896..3.100 only).",
			spec: { kind: "lyapunov", initial: RMINUS, transient_periods: 100, periods: 300,
				sweep: { parameter: "gamma", from: 3.1, to: 2.5, count: 61, mode: "follow" } } },
		{ id: "fig4-bif", label: "Figs 2 + 4 together: diagram with the largest exponent",
			note: "A bifurcation sweep with lyapunov: true (the exponent plotted under the diagram).",
			spec: { kind: "bifurcation", parameter: "gamma", from: 2.5, to: 3.1, count: 121, mode: "follow",
				initial: [1, 3, 0], transient_periods: 150, sample_periods: 64, lyapunov: true } },
		{ id: "fig6a", label: "Fig. 6(a): 1T, attractor of Fig. 2 (gamma 3.0)",
			note: "Phase portrait after 300 periods, with its Poincaré points.", spec: portrait(3.0, RPLUS, 20) },
		{ id: "fig6b", label: "Fig. 6(b): 2T (gamma 3.058)", spec: portrait(3.058, RPLUS, 20) },
		{ id: "fig6c", label: "Fig. 6(c): 4T (gamma 3.065)", spec: portrait(3.065, RPLUS, 20) },
		{ id: "fig6d", label: "Fig. 6(d): chaos (gamma 3.07)", spec: portrait(3.07, RPLUS, 200) },
		{ id: "fig7a", label: "Fig. 7(a): 1T, attractor of Fig. 3 (gamma 3.082)", spec: portrait(3.082, RMINUS, 20) },
		{ id: "fig7b", label: "Fig. 7(b): 2T (gamma 3.09)", spec: portrait(3.09, RMINUS, 20) },
		{ id: "fig7c", label: "Fig. 7(c): 4T (gamma 3.096)", spec: portrait(3.096, RMINUS, 20) },
		{ id: "fig7d", label: "Fig. 7(d): chaos (gamma 3.1)", spec: portrait(3.1, RMINUS, 200) },
		{ id: "fig8", label: "Fig. 8: time history and power spectrum (gamma 3.03)",
			note: "256 periods after 300 dropped, 128 samples a period (a 1T orbit looks like one closed curve, not a tangle of chords); Welch PSD of beta_dot in 8 segments. The paper calls this motion chaotic; gimbal finds it periodic (tests/figures/REPORT.md, (e)), so the spectrum shows lines.",
			spec: { kind: "simulate", model: { gamma: 3.03 }, initial: [-2, -3, 3], transient: 300 * T,
				t_end: 556 * T, integrator: dop(1e-9), output: { max_points: 256 * 128,
					spectrum: { component: 2, segments: 8 } } } },
		{ id: "fig8-chaos", label: "Fig. 8 beside chaos: the spectrum at gamma 3.07 (attractor of Fig. 2)",
			note: "gimbal finds gamma 3.03 periodic (tests/figures/REPORT.md, (e)): its spectrum is lines at the harmonics of eta. This is a chaotic run for contrast: a broadband spectrum.",
			spec: { kind: "simulate", model: { gamma: 3.07 }, initial: RPLUS, transient: 300 * T,
				t_end: 556 * T, integrator: dop(1e-9), output: { max_points: 256 * 128,
					spectrum: { component: 2, segments: 8 } } } },
		{ id: "fig9a", label: "Fig. 9(a): IHB, 1T of the attractor of Fig. 2 (gamma 3.0)",
			note: "Incremental harmonic balance with N = 96 harmonics; compare with Fig. 6(a).",
			spec: { kind: "ihb", model: { gamma: 3.0 }, q: 1, harmonics: 96, initial: RPLUS, max_points: 2048 } },
		{ id: "fig9b", label: "Fig. 9(b): IHB, 2T (gamma 3.059)",
			note: "A 2T orbit needs about twice the harmonics of Omega/2 of a 1T orbit (N = 256 here: stable, as the bifurcation job finds at 3.059).",
			spec: { kind: "ihb", model: { gamma: 3.059 }, q: 2, harmonics: 256, guess: "shooting", initial: RPLUS, max_points: 2048 } },
		{ id: "fig9c", label: "Fig. 9(c): IHB, 4T (gamma 3.0648)",
			note: "A 4T orbit needs about four times the harmonics (N = 320 of Omega/4 here; with 128 the truncated solution is too far off and comes out unstable).",
			spec: { kind: "ihb", model: { gamma: 3.0648 }, q: 4, harmonics: 320, guess: "shooting", initial: RPLUS, max_points: 2048 } },
		{ id: "fig10a", label: "Fig. 10(a): IHB, 1T of the attractor of Fig. 3 (gamma 3.082)",
			spec: { kind: "ihb", model: { gamma: 3.082 }, q: 1, harmonics: 96, initial: RMINUS, max_points: 2048 } },
		{ id: "fig10b", label: "Fig. 10(b): IHB, 2T (gamma 3.0898)",
			spec: { kind: "ihb", model: { gamma: 3.0898 }, q: 2, harmonics: 256, guess: "shooting", initial: RMINUS, max_points: 2048 } },
		{ id: "fig10c", label: "Fig. 10(c): IHB, 4T (gamma 3.0964)",
			spec: { kind: "ihb", model: { gamma: 3.0964 }, q: 4, harmonics: 320, guess: "shooting", initial: RMINUS, max_points: 2048 } },
		{ id: "fig11", label: "Fig. 11: branch diagram, R+ (continuation, compare Fig. 2)",
			note: "The 1T orbit of R+ at gamma 2.95 continued over 2.86..3.1 by pseudo-arclength on the shooting equations, switching onto the 2T and 4T branches at the period doublings (tests/figures/specs/ihbcont_plus.json; about 5 s). Stable parts solid, unstable dashed; folds and doublings labelled.",
			spec: CONT_PLUS },
		{ id: "fig12", label: "Fig. 12: branch diagram, R- (continuation, compare Fig. 3)",
			note: "The same for R- (tests/figures/specs/ihbcont_minus.json).",
			spec: CONT_MINUS },
		{ id: "fig12-ihb", label: "Fig. 12 on the IHB equations: R- near its first doubling",
			note: "Continuation on the harmonic-balance equations themselves (N = 192, gamma 3.078..3.09; tests/figures/specs/ihbcont_minus_on_ihb.json): the period doubling at 3.084223, 3e-6 from shooting's.",
			spec: { kind: "ihb", model: { gamma: 3.08 }, q: 1, harmonics: 192, max_points: 2,
				initial: [-0.025557110792, -0.205927904987, -0.143875517766],
				continuation: { from: 3.078, to: 3.09, on: "ihb" } } },
		/* Figs 18, 19: the largest exponent against an open-loop torque, as Lyapunov sweeps
		 * over model.torque (a constant torque, a periodic one). The paper's gamma 2.91 and
		 * 3.03 are periodic in this model (tests/figures/REPORT.md); the chaotic settings
		 * are the project's own (set O at 2.822, R+ at 3.077; R- at the paper's 3.1). */
		{ id: "fig18-chaos", label: "Fig. 18, chaotic setting: exponent against a constant torque (gamma 2.822, set O)",
			note: "The chaotic set O at gamma 2.822 (exponent +0.024 per tau without torque) against m = 0..0.01 (51 values, each from the same start): chaos ends at the first torque step.",
			spec: torqueSweep(2.822, O_START, { type: "constant", value: 0 }, "torque.value", 0, 0.01) },
		{ id: "fig18a", label: "Fig. 18(a) at the paper's gamma 2.91: constant torque",
			note: "gamma 2.91 is periodic in this model (REPORT.md): the exponent stays below zero.",
			spec: torqueSweep(2.91, [1, 3, 0], { type: "constant", value: 0 }, "torque.value", 0, 0.1) },
		{ id: "fig18b", label: "Fig. 18(b) at the paper's gamma 3.1: constant torque (R-, chaotic here)",
			spec: torqueSweep(3.1, RMINUS, { type: "constant", value: 0 }, "torque.value", 0, 0.1) },
		{ id: "fig19a-chaos", label: "Fig. 19(a), chaotic setting: periodic torque, Omega = eta (gamma 2.822)",
			spec: torqueSweep(2.822, O_START, { type: "periodic", amplitude: 0, omega: 0.12 }, "torque.amplitude", 0, 0.1) },
		{ id: "fig19a", label: "Fig. 19(a) at the paper's gamma 2.91: periodic torque, Omega = eta",
			spec: torqueSweep(2.91, [1, 3, 0], { type: "periodic", amplitude: 0, omega: 0.12 }, "torque.amplitude", 0, 0.1) },
		{ id: "fig19b-chaos", label: "Fig. 19(b), chaotic setting: periodic torque, Omega = 0.2 (gamma 3.077, R+)",
			note: "The paper does not give its Omega != eta: 0.2 here (5/3 eta).",
			spec: torqueSweep(3.077, R_CHAOS, { type: "periodic", amplitude: 0, omega: 0.2 }, "torque.amplitude", 0, 1) },
		{ id: "fig19b", label: "Fig. 19(b) at the paper's gamma 3.03: periodic torque, Omega = 0.2",
			spec: torqueSweep(3.03, [-2, -3, 3], { type: "periodic", amplitude: 0, omega: 0.2 }, "torque.amplitude", 0, 1) },
		/* The control kind (CONTROL.md, issue 13): Figs 18-19 as scans, sections 9-13 as
		 * single runs, at the project's chaotic settings (the paper's 2.91 and 3.03 are
		 * periodic here) and at the paper's gamma where it says which. */
		{ id: "ctl-fig18", label: "Control, Fig. 18: constant torque scan (gamma 2.822, set O)",
			note: "A control scan: the largest exponent of the controlled run against the torque value (each value a task).",
			spec: { kind: "control", model: { gamma: 2.822 }, initial: O_START, strategy: { type: "constant_torque", value: 0, t_on_periods: 20 },
				periods: 200, transient_periods: 50, scan: { parameter: "value", from: 0, to: 0.01, count: 21 } } },
		{ id: "ctl-fig19a", label: "Control, Fig. 19(a): periodic torque scan, Omega = eta (gamma 2.822)",
			spec: { kind: "control", model: { gamma: 2.822 }, initial: O_START, strategy: { type: "periodic_torque", amplitude: 0, t_on_periods: 20 },
				periods: 200, transient_periods: 50, scan: { parameter: "amplitude", from: 0, to: 0.1, count: 21 } } },
		{ id: "ctl-fig19b", label: "Control, Fig. 19(b): periodic torque scan, Omega = 0.2 (gamma 3.077, R+)",
			spec: { kind: "control", model: { gamma: 3.077 }, initial: R_CHAOS, strategy: { type: "periodic_torque", amplitude: 0, omega: 0.2, t_on_periods: 20 },
				periods: 200, transient_periods: 50, scan: { parameter: "amplitude", from: 0, to: 1, count: 21 } } },
		{ id: "ctl-sec8", label: "Control, section 8: a constant torque 0.004 (gamma 2.822)",
			spec: { kind: "control", model: { gamma: 2.822 }, initial: O_START, strategy: { type: "constant_torque", value: 0.004, t_on_periods: 20 },
				periods: 200, transient_periods: 100 } },
		{ id: "ctl-sec9", label: "Control, section 9: a periodic torque, Omega = eta (gamma 2.822)",
			spec: { kind: "control", model: { gamma: 2.822 }, initial: O_START, strategy: { type: "periodic_torque", amplitude: 0.05, t_on_periods: 20 },
				periods: 200, transient_periods: 100 } },
		{ id: "ctl-sec10", label: "Control, section 10: square-wave dither in the nonlinearity (gamma 3.077)",
			note: "Amplitude 0.2 (the paper's), 20 cycles per tau unit (the paper's 2000 has no unit).",
			spec: { kind: "control", model: { gamma: 3.077 }, initial: R_CHAOS, strategy: { type: "dither", amplitude: 0.2, frequency: 20, t_on_periods: 20 },
				periods: 120, transient_periods: 60 } },
		{ id: "ctl-sec11", label: "Control, section 11: delayed feedback (Pyragas, gamma 3.077)",
			note: "K = 0.05 on beta_dot, tau_d = T: the effort falls towards zero on the unstable 1T orbit found by shooting.",
			spec: { kind: "control", model: { gamma: 3.077 }, initial: R_CHAOS, strategy: { type: "delayed_feedback", gain: 0.05, t_on_periods: 20 },
				periods: 120, transient_periods: 60 } },
		{ id: "ctl-sec11-scan", label: "Control, section 11: delayed feedback, a gain scan (gamma 3.077)",
			spec: { kind: "control", model: { gamma: 3.077 }, initial: R_CHAOS, strategy: { type: "delayed_feedback", gain: 0, t_on_periods: 20 },
				periods: 120, transient_periods: 60, scan: { parameter: "gain", from: 0, to: 0.2, count: 21 } } },
		{ id: "ctl-sec12", label: "Control, section 12: adaptive control of gamma (gamma 3.077)",
			note: "The report's setting (tests/figures/specs/control_adaptive.json): the sampled law, gamma += T epsilon (beta_dot(nT) - 0.2557) once a period, toward the R+ 1T orbit's beta_dot at gamma 3.",
			spec: { kind: "control", model: { gamma: 3.077 }, initial: R_CHAOS, strategy: { type: "adaptive", parameter: "gamma", epsilon: 0.002, G: "linear",
				output: "beta_dot", x_s: 0.2557, sampled: true, t_on_periods: 100 },
				periods: 200, transient_periods: 100 } },
		{ id: "ctl-sec13", label: "Control, section 13: bang-bang control, the plain relay (gamma 3.077)",
			note: "u = -K sgn(e) on the alpha axis while |e| > delta, e = alpha_dot(tau) - alpha_dot(tau - T): K 0.01, delta 0.01; the relay falls silent on a 1T orbit.",
			spec: { kind: "control", model: { gamma: 3.077 }, initial: R_CHAOS, strategy: { type: "bang_bang", gain: 0.01, threshold: 0.01,
				output: "alpha_dot", channel: "alpha", t_on_periods: 20 }, periods: 200, transient_periods: 100 } },
		{ id: "ctl-sec13-rates", label: "Control, section 13: bang-bang by the paper's rate-cancelling law (gamma 3.069)",
			note: "law rates: u = [alpha_dot'(tau - T) - f(x) - K sgn(e)] / g, so e' = -K sgn(e). |e| is held within delta and the switching fraction decays, but a residual effort stays; no exponent (a neutral delay equation).",
			spec: { kind: "control", model: { gamma: 3.069 }, initial: R_CHAOS, strategy: { type: "bang_bang", law: "rates", gain: 0.01, threshold: 0.001,
				output: "alpha_dot", channel: "alpha", t_on_periods: 20 }, periods: 100, transient_periods: 50 } },
		{ id: "stab", label: "Section 3: stability of the equilibria (gamma 0..3.1 chart)",
			spec: { kind: "stability", model: { gamma: 0 },
				chart: { gamma: { from: 0, to: 3.1, count: 63 }, eta: { from: 0.12, to: 0.12, count: 1 } } } },
	];

	/*
	 * Views: several jobs drawn in one overlay (app.js), each spec one of the presets'
	 * (so a job already run is a cache hit). name: the job's name in the legend.
	 */
	const spec = (id) => PRESETS.find((p) => p.id === id).spec;
	const VIEWS = [
		{ id: "figs23", label: "Figs 2 + 3: both branches in one diagram",
			note: "R+ (Fig. 2, swept up from 2.5) and R- (Fig. 3, followed down from 3.1), coloured by job; they coexist on gamma 2.896..3.078.",
			jobs: [{ name: "R+ (Fig. 2)", spec: spec("fig2") }, { name: "R- (Fig. 3)", spec: spec("fig3") }] },
		{ id: "figs45", label: "Figs 4 + 5: the largest exponent of both branches",
			jobs: [{ name: "R+ (Fig. 4)", spec: spec("fig4") }, { name: "R- (Fig. 5)", spec: spec("fig5") }] },
		{ id: "fig11-on-2", label: "Fig. 11 over Fig. 2: branches on the bifurcation diagram",
			jobs: [{ name: "diagram (Fig. 2)", spec: spec("fig2") }, { name: "branches R+ (Fig. 11)", spec: CONT_PLUS }] },
		{ id: "fig12-on-3", label: "Fig. 12 over Fig. 3: branches on the bifurcation diagram",
			jobs: [{ name: "diagram (Fig. 3)", spec: spec("fig3") }, { name: "branches R- (Fig. 12)", spec: CONT_MINUS }] },
		{ id: "fig9a-on-6a", label: "Fig. 9(a): the IHB orbit on the integrated trajectory (gamma 3.0)",
			jobs: [{ name: "integrated (Fig. 6(a))", spec: spec("fig6a") }, { name: "IHB (Fig. 9(a))", spec: spec("fig9a") }] },
		{ id: "fig9b-on-6b", label: "Fig. 9(b): 2T, IHB on integration (gamma 3.059)",
			jobs: [{ name: "integrated", spec: portrait(3.059, RPLUS, 20) }, { name: "IHB", spec: spec("fig9b") }] },
		{ id: "fig10a-on-7a", label: "Fig. 10(a): IHB on integration, R- (gamma 3.082)",
			jobs: [{ name: "integrated (Fig. 7(a))", spec: spec("fig7a") }, { name: "IHB (Fig. 10(a))", spec: spec("fig10a") }] },
		{ id: "fig10b-on-7b", label: "Fig. 10(b): 2T, IHB on integration, R- (gamma 3.0898)",
			jobs: [{ name: "integrated", spec: portrait(3.0898, RMINUS, 20) }, { name: "IHB", spec: spec("fig10b") }] },
	];

	global.GbForms = { PRESETS, VIEWS, T };
})(window);

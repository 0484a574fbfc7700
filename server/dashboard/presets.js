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

	const PRESETS = [
		{ id: "fig2", label: "Fig. 2: bifurcation diagram, one attractor",
			note: "gamma 2.5..3.1 followed from (1, 3, 0); 201 values x 64 section points (about 20 s).",
			spec: { kind: "bifurcation", parameter: "gamma", from: 2.5, to: 3.1, count: 201, mode: "follow",
				initial: [1, 3, 0], transient_periods: 200, sample_periods: 64 } },
		{ id: "fig2-quick", label: "Fig. 2, quick (31 values, short transients)",
			note: "A small version of Fig. 2 that takes a second or two.",
			spec: { kind: "bifurcation", parameter: "gamma", from: 2.5, to: 3.1, count: 31, mode: "follow",
				initial: [1, 3, 0], transient_periods: 40, sample_periods: 32 } },
		{ id: "fig3", label: "Fig. 3: bifurcation diagram, the other attractor",
			note: "The same sweep followed from (-2, -3, -2).",
			spec: { kind: "bifurcation", parameter: "gamma", from: 2.5, to: 3.1, count: 201, mode: "follow",
				initial: [-2, -3, -2], transient_periods: 200, sample_periods: 64 } },
		{ id: "fig4", label: "Fig. 4: Lyapunov exponents, attractor of Fig. 2",
			note: "The three exponents over gamma 2.5..3.1 (61 values, follow mode from (1, 3, 0)).",
			spec: { kind: "lyapunov", initial: [1, 3, 0], transient_periods: 100, periods: 300,
				sweep: { parameter: "gamma", from: 2.5, to: 3.1, count: 61, mode: "follow" } } },
		{ id: "fig5", label: "Fig. 5: Lyapunov exponents, attractor of Fig. 3",
			note: "The same from (-2, -3, -2).",
			spec: { kind: "lyapunov", initial: [-2, -3, -2], transient_periods: 100, periods: 300,
				sweep: { parameter: "gamma", from: 2.5, to: 3.1, count: 61, mode: "follow" } } },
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
			note: "512 periods after 300 dropped; Welch PSD of beta_dot in 8 segments. The paper calls this motion chaotic; gimbal finds it periodic (tests/figures/REPORT.md, (e)), so the spectrum shows lines.",
			spec: { kind: "simulate", model: { gamma: 3.03 }, initial: [-2, -3, 3], transient: 300 * T,
				t_end: 812 * T, integrator: dop(1e-9), output: { max_points: 20000,
					spectrum: { component: 2, segments: 8 } } } },
		{ id: "fig8-chaos", label: "Fig. 8 beside chaos: the spectrum at gamma 3.07 (attractor of Fig. 2)",
			note: "gimbal finds gamma 3.03 periodic (tests/figures/REPORT.md, (e)): its spectrum is lines at the harmonics of eta. This is a chaotic run for contrast: a broadband spectrum.",
			spec: { kind: "simulate", model: { gamma: 3.07 }, initial: RPLUS, transient: 300 * T,
				t_end: 812 * T, integrator: dop(1e-9), output: { max_points: 20000,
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
		{ id: "stab", label: "Section 3: stability of the equilibria (gamma 0..3.1 chart)",
			spec: { kind: "stability", model: { gamma: 0 },
				chart: { gamma: { from: 0, to: 3.1, count: 63 }, eta: { from: 0.12, to: 0.12, count: 1 } } } },
	];

	global.GbForms = { PRESETS, T };
})(window);

/*
 * app.js: the gimbal dashboard. Talks to the service's HTTP API only (API.md): submits
 * specs from forms built from the service's OpenAPI document (forms.js) or presets
 * (presets.js), lists and watches jobs, and draws results with plot.js. Nothing is
 * fetched from anywhere else.
 *
 * The service is this page's origin, or the one named by ?api=URL (kept in
 * localStorage, confirmed first when a link names an origin not used before), so the
 * page also works when another server hosts it (that service must allow the page's
 * origin: gimbal serve --allow-origin). A bearer token, when the service wants one, is
 * kept per service origin and sent only there, never read from the URL; the event
 * streams are read with fetch() rather than EventSource so that they can carry it.
 */
(function () {
	"use strict";

	const { Plot, download, csvCell, fmt } = window.GbPlot;
	const { PRESETS, VIEWS } = window.GbForms;
	const { build: buildForms } = window.GbFormSchema;
	/* kind -> form (forms.js), from the service's /v1/openapi.json */
	let FORMS = {};
	let formsError = null;     /* why there are no forms: the document could not be read */
	const $ = (id) => document.getElementById(id);
	const FINAL = ["done", "failed", "cancelled"];
	const COLORS = ["#1f6feb", "#cf222e", "#1a7f37", "#8250df", "#bf8700"];
	const LIST_POLL_MS = 2000;
	const MAX_STREAMS = 3;       /* event streams held at once (browsers allow 6 per host) */
	const LIVE_MS = 600;         /* poll of a shown running sweep's finished values */
	const LIVE_KINDS = ["bifurcation", "lyapunov"];   /* drawn as they grow (/partial) */

	const state = {
		api: "",                  /* service base URL without trailing slash; "" = same origin */
		token: "",
		kinds: ["simulate", "bifurcation", "lyapunov", "stability", "ihb"],   /* until the document says */
		jobs: new Map(),          /* id -> latest status document seen */
		streams: new Map(),       /* id -> AbortController of its event stream */
		open: null,               /* id of the job shown */
		cursor: null,             /* next page of the list */
		extra: [],                /* rows of further pages */
		plots: [],
		specs: new Map(),         /* id -> canonical spec (jobs list's key parameters) */
		ticked: new Set(),        /* ids ticked for an overlay */
		overlay: null,            /* {ids, names} of the overlay shown */
	};

	/* ---------------- the service ------------------------------------------------- */

	function url(path) {
		return state.api + path;
	}

	function headers(json) {
		const h = {};
		if (json) h["Content-Type"] = "application/json";
		if (state.token) h.Authorization = "Bearer " + state.token;
		return h;
	}

	/* One request; resolves to {status, doc, headers}. doc is parsed JSON or null. */
	async function api(method, path, body) {
		const r = await fetch(url(path), {
			method, headers: headers(body !== undefined),
			body: body === undefined ? undefined : typeof body === "string" ? body : JSON.stringify(body),
		});
		const text = await r.text();
		let doc = null;
		if (text) {
			try { doc = JSON.parse(text); } catch (e) { doc = { detail: text }; }
		}
		return { status: r.status, doc, headers: r.headers };
	}

	async function checkHealth() {
		const el = $("conn");
		try {
			const r = await api("GET", "/healthz");
			el.textContent = r.status === 200 ? "connected" : "HTTP " + r.status;
			el.className = "conn " + (r.status === 200 ? "ok" : "bad");
			return r.status === 200;
		} catch (e) {
			el.textContent = "unreachable";
			el.className = "conn bad";
			return false;
		}
	}

	/* The service's OpenAPI document: the kinds this build runs (Kind's enum) and the
	 * form of each (its <Kind>Spec schema, forms.js). When it cannot be read, there are
	 * no forms and every spec is written as JSON. */
	async function loadSchema() {
		FORMS = {};
		formsError = null;
		try {
			const r = await api("GET", "/v1/openapi.json");
			if (r.status !== 200) throw new Error("HTTP " + r.status);
			const schemas = r.doc && r.doc.components && r.doc.components.schemas;
			if (!schemas) throw new Error("no components.schemas in it");
			const k = schemas.Kind;
			if (k && Array.isArray(k.enum) && k.enum.length > 0)
				state.kinds = k.enum.slice();
			FORMS = buildForms(r.doc);
		} catch (e) {
			/* keep the built-in list of kinds */
			formsError = e.message || String(e);
		}
		$("fields").dataset.source = formsError === null ? "schema" : "none";
		const kind = $("kind"), fk = $("f-kind"), cur = kind.value;
		kind.replaceChildren(...state.kinds.map((k) => new Option(k, k)));
		fk.replaceChildren(new Option("any", ""), ...state.kinds.map((k) => new Option(k, k)));
		kind.value = state.kinds.includes(cur) ? cur : state.kinds[0];
	}

	/* ---------------- the form ---------------------------------------------------- */

	let formKind = null;

	/* Every field of kind's form, in order. */
	function fieldsOf(kind) {
		return FORMS[kind] ? FORMS[kind].fields : [];
	}

	function togglesOf(kind) {
		return FORMS[kind] ? FORMS[kind].toggles : [];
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

	function errorSlot(p) {
		return el("div", { class: "field-error", "data-for": p, role: "alert", hidden: true });
	}

	function inputId(p, i) {
		return "f" + p.replace(/[^A-Za-z0-9]/g, "_") + (i === undefined ? "" : "_" + i);
	}

	function renderField(f) {
		const id = inputId(f.p);
		let input;
		if (f.type === "sel") {
			input = el("select", { id, "data-p": f.p },
				...f.opts.map((o) => new Option(o === "" ? "(" + (f.ph || "default") + ")" : o, o)));
		} else if (f.type === "bool") {
			input = el("input", { id, type: "checkbox", "data-p": f.p });
			input.checked = !!f.def;
		} else if (f.type === "state") {
			input = el("span", { class: "state", id, "data-p": f.p },
				...[0, 1, 2].map((i) => el("input", { type: "text", id: inputId(f.p, i), size: 6,
					placeholder: f.ph ? f.ph[i] : "", "aria-label": f.label + " " + i, inputmode: "decimal" })));
		} else {
			input = el("input", { id, type: "text", "data-p": f.p, placeholder: f.ph || "",
				inputmode: f.type === "int" ? "numeric" : f.type === "num" ? "decimal" : undefined });
		}
		const row = el("div", { class: "row field" + (f.more ? " more" : ""), "data-field": f.p },
			el("label", { for: f.type === "state" ? inputId(f.p, 0) : id, text: f.label }),
			el("div", { class: "control" }, input, f.hint ? el("span", { class: "hint", text: f.hint }) : null,
				errorSlot(f.p)));
		return row;
	}

	/* The fieldset of a node of the form (forms.js): a group of top-level fields, or an
	 * object's fields (with a switch when it is a toggle), nested objects inside it. */
	function renderNode(node) {
		const fs = el("fieldset", { "data-group": node.p || node.legend, class: node.p ? "object" : "group" });
		const legend = el("legend", {});
		if (node.toggle) {
			const cb = el("input", { type: "checkbox", id: inputId(node.p), "data-toggle": node.p });
			cb.addEventListener("change", () => fs.classList.toggle("off", !cb.checked));
			legend.append(cb, " ", el("label", { for: cb.id, text: node.legend }));
			fs.classList.add("off");
		} else {
			legend.textContent = node.legend;
		}
		fs.append(legend);
		if (node.hint) fs.append(el("p", { class: "note", text: node.hint }));
		if (node.p) fs.append(errorSlot(node.p));
		let more = null;
		for (const item of node.items) {
			const part = item.items ? renderNode(item) : renderField(item);
			if (item.more) {
				if (!more) more = el("details", { class: "more-fields" }, el("summary", { text: "more" }));
				more.append(part);
			} else {
				fs.append(part);
			}
		}
		if (more) fs.append(more);
		return fs;
	}

	function renderForm(kind) {
		formKind = kind;
		const box = $("fields");
		box.replaceChildren();
		const form = FORMS[kind];
		if (!form || form.groups.length === 0) {
			box.append(el("p", { class: "note", text: formsError !== null ?
				"The service's OpenAPI document (/v1/openapi.json) could not be read (" + formsError + "), so " +
				"this page has no forms: write the spec under 'Spec as JSON' (the service checks it and names any bad field)." :
				"No form for '" + kind + "' in the service's OpenAPI document: write the spec under " +
				"'Spec as JSON' (the service checks it and names any bad field)." }));
			$("raw-box").open = true;
			$("raw-use").checked = true;
		} else {
			for (const g of form.groups) box.append(renderNode(g));
		}
		syncRaw();
	}

	function setAt(obj, p, v) {
		const parts = p.split("/").slice(1);
		let o = obj;
		for (let i = 0; i < parts.length - 1; i++) {
			if (typeof o[parts[i]] !== "object" || o[parts[i]] === null) o[parts[i]] = {};
			o = o[parts[i]];
		}
		o[parts[parts.length - 1]] = v;
	}

	function getAt(obj, p) {
		let o = obj;
		for (const k of p.split("/").slice(1)) {
			if (o === null || typeof o !== "object" || !(k in o)) return undefined;
			o = o[k];
		}
		return o;
	}

	/* The text of a number field as JSON: a number when it reads as one, else the text
	 * itself, so that the service (not this page) says what is wrong with it. */
	function numeric(text) {
		const t = text.trim();
		if (t === "") return undefined;
		/* "300 T": forcing periods, sent in tau (T = 2 pi / eta, eta from the form or the
		 * paper's 0.12), the README's one time convention; n 2 pi / eta, rounded as the
		 * service's {"periods": n} is, so both give one job id */
		const m = /^(\S+)\s*T$/.exec(t);
		if (m && isFinite(Number(m[1]))) {
			const etaBox = document.getElementById(inputId("/model/eta"));
			const eta = etaBox && isFinite(Number(etaBox.value)) && Number(etaBox.value) > 0 ? Number(etaBox.value) : 0.12;
			return Number(m[1]) * 2 * Math.PI / eta;
		}
		const n = Number(t);
		return t !== "" && isFinite(n) ? n : t;
	}

	function toggledOff(p) {
		for (const cb of document.querySelectorAll("#fields [data-toggle]"))
			if (!cb.checked && (p === cb.dataset.toggle || p.startsWith(cb.dataset.toggle + "/")))
				return true;
		return false;
	}

	/* The spec the form describes. */
	function formSpec() {
		const spec = { kind: formKind };
		for (const cb of document.querySelectorAll("#fields [data-toggle]"))
			if (cb.checked) setAt(spec, cb.dataset.toggle, {});
		for (const f of fieldsOf(formKind)) {
			if (toggledOff(f.p)) continue;
			if (f.only) {   /* a union member's field: only with that member's type */
				const sel = $(inputId(f.only.sel));
				if (sel && sel.value !== "" && !f.only.values.includes(sel.value)) continue;
			}
			/* a field not on the page (an event of the form left before a kind's switch
			 * rendered its fields) holds nothing */
			if (!$(inputId(f.p, f.type === "state" ? 0 : undefined))) continue;
			let v;
			if (f.type === "state") {
				const xs = [0, 1, 2].map((i) => $(inputId(f.p, i)).value.trim());
				if (xs.every((x) => x === "")) continue;
				v = xs.map((x) => numeric(x) === undefined ? null : numeric(x));
			} else if (f.type === "bool") {
				/* only a box moved off its default is sent: a union's box (dither's
				 * "averaged" in a control strategy) is unknown to the other members */
				v = $(inputId(f.p)).checked;
				if (v === !!f.def) continue;
			} else if (f.type === "sel") {
				const s = $(inputId(f.p)).value;
				if (s === "") continue;
				v = f.int ? Number(s) : s;
			} else if (f.type === "text") {
				const s = $(inputId(f.p)).value.trim();
				if (s === "") continue;
				v = s;
			} else {
				v = numeric($(inputId(f.p)).value);
			}
			if (v !== undefined) setAt(spec, f.p, v);
		}
		return spec;
	}

	/* An explicit, evenly spaced list of values (as canonical specs have) as from/to/count. */
	function valuesAsRange(o) {
		const v = o && o.values;
		if (!Array.isArray(v) || v.length === 0 || "from" in o || "to" in o || "count" in o) return;
		const n = v.length, step = n > 1 ? (v[n - 1] - v[0]) / (n - 1) : 0;
		for (let i = 0; i < n; i++)
			if (Math.abs(v[i] - (v[0] + i * step)) > 1e-9 * (1 + Math.abs(v[i]))) return;
		o.from = v[0];
		o.to = v[n - 1];
		o.count = n;
		delete o.values;
	}

	/* The pointers of spec's leaves that no field of the form holds. */
	function unrepresented(spec) {
		const known = new Set(["/kind", ...togglesOf(spec.kind), ...fieldsOf(spec.kind).map((f) => f.p)]), out = [];
		const walk = (o, p) => {
			if (o !== null && typeof o === "object" && !Array.isArray(o))
				for (const [k, v] of Object.entries(o)) walk(v, p + "/" + k);
			else if (!known.has(p))
				out.push(p);
		};
		walk(spec, "");
		return out;
	}

	/* Fill the form from spec; what the form cannot hold goes to the JSON text, which is
	 * then what Submit sends. */
	function loadSpec(spec) {
		spec = JSON.parse(JSON.stringify(spec));
		valuesAsRange(spec);
		if (spec.sweep) valuesAsRange(spec.sweep);
		fillForm(spec);
		const rest = unrepresented(spec);
		if (rest.length > 0 || fieldsOf(spec.kind).length === 0) {
			$("raw").value = JSON.stringify(spec, null, 1);
			$("raw-use").checked = true;
			$("raw-box").open = true;
			$("submit-status").textContent = rest.length ? "the form cannot hold " + rest.join(", ") + ": sending the JSON text" : "";
		}
	}

	/* Fill the form from spec (fields absent from it are cleared). */
	function fillForm(spec) {
		if (spec.kind && spec.kind !== formKind) {
			$("kind").value = spec.kind;
			renderForm(spec.kind);
		}
		for (const cb of document.querySelectorAll("#fields [data-toggle]")) {
			cb.checked = getAt(spec, cb.dataset.toggle) !== undefined;
			cb.dispatchEvent(new Event("change"));
		}
		for (const f of fieldsOf(formKind)) {
			const v = getAt(spec, f.p);
			if (f.type === "state") {
				[0, 1, 2].forEach((i) => { $(inputId(f.p, i)).value = Array.isArray(v) && v[i] !== undefined ? String(v[i]) : ""; });
			} else if (f.type === "bool") {
				$(inputId(f.p)).checked = v === undefined ? !!f.def : !!v;
			} else if (v !== null && typeof v === "object" && typeof v.periods === "number") {
				$(inputId(f.p)).value = v.periods + " T";      /* a time in forcing periods */
			} else {
				$(inputId(f.p)).value = v === undefined ? "" : String(v);
			}
		}
		$("raw-use").checked = false;
		syncRaw();
	}

	function syncRaw() {
		if (!$("raw-use").checked)
			$("raw").value = JSON.stringify(formSpec(), null, 1);
	}

	function clearErrors() {
		for (const e of document.querySelectorAll(".field-error")) {
			e.hidden = true;
			e.textContent = "";
		}
		for (const e of document.querySelectorAll(".field.invalid")) e.classList.remove("invalid");
		$("form-error").hidden = true;
	}

	/* Show problem p: next to the field its pointer names (or the nearest enclosing one),
	 * else above the submit button. */
	function showProblem(p, status) {
		const detail = (p && (p.detail || p.title)) || "HTTP " + status;
		const ptr = p && typeof p.pointer === "string" ? p.pointer : null;
		if (ptr !== null && $("raw-use").checked) {
			const e = $("raw-error");
			e.textContent = detail + " (at " + (ptr || "/") + ")";
			e.dataset.for = ptr;
			e.hidden = false;
			return;
		}
		if (ptr !== null) {
			for (let q = ptr; q !== ""; q = q.slice(0, q.lastIndexOf("/"))) {
				const slot = document.querySelector('#fields .field-error[data-for="' + CSS.escape(q) + '"]');
				if (slot && !toggledOff(q)) {
					slot.textContent = detail;
					slot.hidden = false;
					const row = slot.closest(".field");
					if (row) {
						row.classList.add("invalid");
						const d = row.closest("details");
						if (d) d.open = true;
					}
					return;
				}
			}
		}
		const e = $("form-error");
		e.textContent = detail + (ptr !== null ? " (at " + (ptr || "/") + ")" : "");
		e.hidden = false;
	}

	async function submit(ev) {
		ev.preventDefault();
		clearErrors();
		let body;
		if ($("raw-use").checked) {
			body = $("raw").value;
		} else {
			body = formSpec();
			syncRaw();
		}
		$("submit").disabled = true;
		$("submit-status").textContent = "submitting…";
		try {
			const r = await api("POST", "/v1/jobs", body);
			if (r.status === 200 || r.status === 202) {
				$("submit-status").textContent = r.doc.cached ? "cached: the result was already there" :
					r.doc.status !== "queued" ? "the same job is " + r.doc.status + " already" : "submitted";
				remember(r.doc);
				watch(r.doc.id);
				openJob(r.doc.id);
				refreshList();
			} else {
				$("submit-status").textContent = "";
				showProblem(r.doc, r.status);
			}
		} catch (e) {
			$("submit-status").textContent = "";
			showProblem({ detail: "the service could not be reached (" + e.message + ")" }, 0);
		} finally {
			$("submit").disabled = false;
		}
	}

	/* ---------------- jobs: list, queue, live progress ---------------------------- */

	function remember(doc) {
		const old = state.jobs.get(doc.id) || {};
		state.jobs.set(doc.id, Object.assign(old, doc));
	}

	function when(ts) {
		if (!ts) return "";
		const d = new Date(ts);
		return isNaN(d) ? ts : d.toLocaleString();
	}

	function progressBar(doc) {
		const p = Math.max(0, Math.min(1, Number(doc.progress) || 0));
		const bar = el("span", { class: "bar", role: "progressbar", "aria-valuenow": Math.round(p * 100),
			"aria-valuemin": 0, "aria-valuemax": 100 }, el("i", {}));
		bar.firstChild.style.width = (p * 100).toFixed(1) + "%";
		return bar;
	}

	/* The parameters that tell one job from another, as short text, from its spec. */
	function keyParams(kind, spec) {
		if (!spec || typeof spec !== "object") return "";
		const m = spec.model || {}, out = [];
		const range = (o, name) => {
			const v = Array.isArray(o.values) ? o.values : null;
			if (v && v.length > 1) return (name || o.parameter || "gamma") + " " + fmt(v[0]) + ".." + fmt(v[v.length - 1]) + " x" + v.length;
			if (v) return (name || o.parameter || "gamma") + " " + fmt(v[0]);
			if ("from" in o) return (name || o.parameter || "gamma") + " " + fmt(o.from) + ".." + fmt(o.to) + " x" + o.count;
			return "";
		};
		const integ = (it) => !it ? "" : it.method ? it.method + (it.rtol !== undefined ? " " + fmt(it.rtol) : it.h !== undefined ? " h " + fmt(it.h) : "") :
			it.error !== undefined ? "error " + fmt(it.error) : "";
		const x0 = (x) => Array.isArray(x) ? "from (" + x.map((v) => fmt(Number(v))).join(", ") + ")" : "";
		const T = 2 * Math.PI / (m.eta || 0.12);
		if (kind === "bifurcation") {
			out.push(range(spec), spec.mode || "", x0(spec.initial));
		} else if (kind === "lyapunov") {
			out.push(spec.sweep ? range(spec.sweep) : "gamma " + fmt(m.gamma), (spec.periods || "") + (spec.periods ? " T" : ""), x0(spec.initial));
		} else if (kind === "simulate") {
			out.push("gamma " + fmt(m.gamma), "tau " + fmt(spec.transient || 0) + ".." + fmt(spec.t_end) +
				" (" + fmt((spec.t_end - (spec.transient || 0)) / T) + " T kept)", integ(spec.integrator));
		} else if (kind === "ihb") {
			out.push("gamma " + fmt(m.gamma), "q " + spec.q, spec.method || "", spec.harmonics ? "N " + spec.harmonics : "");
			if (spec.continuation) out.push("continued " + fmt(spec.continuation.from) + ".." + fmt(spec.continuation.to));
		} else if (kind === "stability") {
			out.push(spec.chart ? "chart " + range(spec.chart.gamma || {}, "gamma") : "gamma " + fmt(m.gamma));
		} else if (kind === "basin") {
			out.push("gamma " + fmt(m.gamma), spec.method || "", spec.grid ? "grid " + JSON.stringify(spec.grid).slice(0, 30) : "");
		} else {
			if (m.gamma !== undefined) out.push("gamma " + fmt(m.gamma));
			const st = spec.strategy;
			if (st && st.type) {
				const keys = { constant_torque: ["value"], periodic_torque: ["amplitude", "omega"], dither: ["amplitude", "frequency", "where"],
					delayed_feedback: ["gain", "delay_periods"], adaptive: ["parameter", "epsilon", "G"], bang_bang: ["law", "gain", "threshold"] }[st.type] || [];
				out.push(st.type + keys.filter((k) => st[k] !== undefined).map((k) => " " + k + " " + (typeof st[k] === "number" ? fmt(st[k]) : st[k])).join(""));
			}
			if (spec.scan) out.push("scan " + range(spec.scan, spec.scan.parameter));
		}
		if (m.torque && m.torque.type) out.push("torque " + m.torque.type);
		return out.filter((t) => t).join(", ");
	}

	/* The canonical specs of listed jobs, fetched once each (a spec never changes), a few
	 * at a time; each row's key parameters are filled in when its spec arrives. */
	const specQueue = [];
	let specBusy = 0;
	function wantSpec(id) {
		if (state.specs.has(id) || specQueue.includes(id)) return;
		specQueue.push(id);
		pumpSpecs();
	}
	function pumpSpecs() {
		while (specBusy < 4 && specQueue.length) {
			const id = specQueue.shift();
			specBusy++;
			api("GET", "/v1/jobs/" + id).then((r) => {
				if (r.status === 200 && r.doc && r.doc.spec) {
					state.specs.set(id, r.doc.spec);
					for (const td of document.querySelectorAll('#jobs tr[data-id="' + id + '"] td.params'))
						td.textContent = keyParams(r.doc.kind, r.doc.spec);
				}
			}).catch(() => {}).finally(() => { specBusy--; pumpSpecs(); });
		}
	}

	function updateOverlayButton() {
		const n = state.ticked.size;
		$("overlay").disabled = n < 1;
		$("overlay").textContent = n > 0 ? "Overlay the ticked jobs (" + n + ")" : "Overlay the ticked jobs";
	}

	function jobRow(doc) {
		const tr = el("tr", { "data-id": doc.id, class: doc.id === state.open ? "selected" : "" });
		const tick = el("input", { type: "checkbox", class: "tick", "aria-label": "overlay " + doc.id.slice(0, 8) });
		tick.checked = state.ticked.has(doc.id);
		tick.addEventListener("change", () => {
			if (tick.checked) state.ticked.add(doc.id); else state.ticked.delete(doc.id);
			updateOverlayButton();
		});
		if (doc.spec) state.specs.set(doc.id, doc.spec);
		const spec = state.specs.get(doc.id);
		if (!spec) wantSpec(doc.id);
		const st = el("td", { class: "st " + doc.status }, el("span", { text: doc.status + (doc.cached ? " (cached)" : "") }));
		if (doc.status === "running" || doc.status === "queued") st.append(progressBar(doc));
		const actions = el("td", { class: "acts" });
		const openB = el("button", { type: "button", class: "small", text: "Open" });
		openB.addEventListener("click", () => openJob(doc.id));
		actions.append(openB);
		if (doc.status === "running" || doc.status === "queued") {
			const c = el("button", { type: "button", class: "small danger", text: "Cancel" });
			c.addEventListener("click", () => cancel(doc.id));
			actions.append(c);
		}
		tr.append(el("td", {}, tick), el("td", { class: "kind", text: doc.kind }),
			el("td", { class: "params", text: spec ? keyParams(doc.kind, spec) : "" }),
			el("td", { class: "mono", text: doc.id.slice(0, 10), title: doc.id }),
			st, el("td", { class: "when", text: when(doc.created_at) }), actions);
		tr.addEventListener("dblclick", () => openJob(doc.id));
		return tr;
	}

	let listTimer = null, listBusy = false;

	async function refreshList() {
		if (listBusy) return;
		listBusy = true;
		try {
			const q = new URLSearchParams({ limit: "50" });
			if ($("f-status").value) q.set("status", $("f-status").value);
			if ($("f-kind").value) q.set("kind", $("f-kind").value);
			const [list, queued, running] = await Promise.all([
				api("GET", "/v1/jobs?" + q),
				api("GET", "/v1/jobs?status=queued&limit=500"),
				api("GET", "/v1/jobs?status=running&limit=500"),
			]);
			if (list.status !== 200) {
				$("jobs").replaceChildren(el("tr", {}, el("td", { colspan: 7, class: "form-error",
					text: (list.doc && list.doc.detail) || "HTTP " + list.status })));
				return;
			}
			for (const d of list.doc.jobs) remember(d);
			state.cursor = list.doc.next_cursor;
			$("jobs").replaceChildren(...list.doc.jobs.concat(state.extra).map(jobRow));
			$("more").hidden = !state.cursor;
			renderQueue(running.status === 200 ? running.doc.jobs : [], queued.status === 200 ? queued.doc.jobs : []);
			for (const d of running.status === 200 ? running.doc.jobs : []) {
				remember(d);
				watch(d.id);
			}
		} catch (e) {
			checkHealth();
		} finally {
			listBusy = false;
		}
	}

	async function moreJobs() {
		if (!state.cursor) return;
		const q = new URLSearchParams({ limit: "50", cursor: state.cursor });
		if ($("f-status").value) q.set("status", $("f-status").value);
		if ($("f-kind").value) q.set("kind", $("f-kind").value);
		const r = await api("GET", "/v1/jobs?" + q);
		if (r.status !== 200) return;
		state.extra = state.extra.concat(r.doc.jobs);
		state.cursor = r.doc.next_cursor;
		$("jobs").append(...r.doc.jobs.map(jobRow));
		$("more").hidden = !state.cursor;
	}

	function renderQueue(running, queued) {
		const q = $("queue");
		q.replaceChildren(el("span", { class: "count", text: running.length + " running · " + queued.length + " queued" }));
		for (const d of running.slice(0, 8)) {
			const item = el("button", { type: "button", class: "qitem", title: d.id, "data-id": d.id },
				el("span", { text: d.kind + " " + d.id.slice(0, 8) }), progressBar(state.jobs.get(d.id) || d));
			item.addEventListener("click", () => openJob(d.id));
			q.append(item);
		}
	}

	function scheduleList() {
		clearInterval(listTimer);
		listTimer = setInterval(() => { if (!document.hidden) refreshList(); }, LIST_POLL_MS);
	}

	/* Follow /v1/jobs/{id}/events (status, progress, end) with fetch, so the token can
	 * be sent. At most MAX_STREAMS at once; the shown job's stream is always kept. */
	function watch(id) {
		if (state.streams.has(id)) return;
		if (state.streams.size >= MAX_STREAMS) {
			const victim = [...state.streams.keys()].find((k) => k !== state.open);
			if (victim === undefined || id !== state.open) return;
			state.streams.get(victim).abort();
			state.streams.delete(victim);
		}
		const ctl = new AbortController();
		state.streams.set(id, ctl);
		(async () => {
			try {
				const r = await fetch(url("/v1/jobs/" + id + "/events"), {
					headers: Object.assign({ Accept: "text/event-stream" }, headers(false)), signal: ctl.signal });
				if (r.status !== 200 || !r.body) return;
				const reader = r.body.pipeThrough(new TextDecoderStream()).getReader();
				let buf = "";
				for (;;) {
					const { value, done } = await reader.read();
					if (done) break;
					buf += value;
					let k;
					while ((k = buf.indexOf("\n\n")) >= 0) {
						sseEvent(id, buf.slice(0, k));
						buf = buf.slice(k + 2);
					}
				}
			} catch (e) {
				/* aborted, or the connection dropped: the list poll carries on */
			} finally {
				if (state.streams.get(id) === ctl) state.streams.delete(id);
			}
		})();
	}

	function sseEvent(id, block) {
		let name = "message";
		const data = [];
		for (const line of block.split("\n")) {
			if (line.startsWith(":")) continue;
			const i = line.indexOf(":");
			const k = i < 0 ? line : line.slice(0, i);
			let v = i < 0 ? "" : line.slice(i + 1);
			if (v.startsWith(" ")) v = v.slice(1);
			if (k === "event") name = v;
			else if (k === "data") data.push(v);
		}
		if (data.length === 0) return;
		let doc;
		try { doc = JSON.parse(data.join("\n")); } catch (e) { return; }
		const job = state.jobs.get(id) || { id };
		if (name === "progress") {
			/* never backwards on the page either (a stream reopened, an old event) */
			job.progress = Math.max(doc.progress, job.status === "running" ? job.progress || 0 : 0);
			job.elapsed_s = doc.elapsed_s;
			job.eta_s = doc.eta_s;
			job.stage = doc.stage;
			job.parameter = doc.parameter;
			job.value = doc.value;
			job.period = doc.period;
			if (job.status === "queued") job.status = "running";
		} else {
			Object.assign(job, doc);
		}
		state.jobs.set(id, job);
		updateProgress(id, job);
		if (name === "end") {
			refreshList();
			if (state.open === id) openJob(id);
			else if (state.overlay && state.overlay.ids.includes(id)) renderOverlay();
		}
	}

	function updateProgress(id, job) {
		for (const bar of document.querySelectorAll('[data-id="' + id + '"] .bar, #result[data-id="' + id + '"] .bar')) {
			const p = Math.max(0, Math.min(1, Number(job.progress) || 0));
			bar.firstChild.style.width = (p * 100).toFixed(1) + "%";
			bar.setAttribute("aria-valuenow", Math.round(p * 100));
		}
		const s = document.querySelector('#result[data-id="' + id + '"] .job-status');
		if (s) s.textContent = job.status + (job.status === "running" ? " " + progressText(job) : "");
	}

	/* "42% · 3.1 s, about 4 s left · sweep at gamma 2.93 (value 85 of 201)", "... ·
	 * recording at period 412.5": the fraction,
	 * the stream's elapsed time and estimate, and the stage the events name with its
	 * parameter value; without one, for a sweep the value its fraction points at (the
	 * tasks of a sweep are its values, and a follow sweep goes through them in order at
	 * about equal cost: near, not exactly). */
	function progressText(job) {
		const p = Math.max(0, Math.min(1, Number(job.progress) || 0));
		let t = (100 * p).toFixed(0) + "%";
		if (typeof job.elapsed_s === "number") t += " · " + fmt(job.elapsed_s) + " s";
		if (typeof job.eta_s === "number") t += ", about " + fmt(Math.round(job.eta_s)) + " s left";
		const spec = state.specs.get(job.id);
		const v = spec && (Array.isArray(spec.values) ? spec.values : spec.sweep && Array.isArray(spec.sweep.values) ? spec.sweep.values : null);
		if (job.stage) {
			t += " · " + job.stage;
			if (job.parameter && typeof job.value === "number") {
				t += " at " + job.parameter + " " + fmt(job.value);
				const i = v ? v.indexOf(job.value) : -1;
				if (i >= 0) t += " (value " + (i + 1) + " of " + v.length + ")";
			}
			/* the forcing period its run in progress reached (simulate, control) */
			if (typeof job.period === "number") t += (job.parameter ? ", period " : " at period ") + job.period.toFixed(1);
		} else if (v && v.length > 1) {
			const i = Math.min(v.length - 1, Math.floor(p * v.length));
			t += " · near " + (spec.parameter || (spec.sweep && spec.sweep.parameter) || "gamma") + " " + fmt(v[i]) +
				" (value " + (i + 1) + " of " + v.length + ")";
		}
		return t;
	}

	async function cancel(id) {
		const r = await api("DELETE", "/v1/jobs/" + id);
		if (r.doc && r.doc.id) remember(r.doc);
		else if (r.status >= 400) alert((r.doc && r.doc.detail) || "HTTP " + r.status);
		refreshList();
		if (state.open === id) openJob(id);
	}

	/* ---------------- one job: status and result -------------------------------- */

	let openSeq = 0;

	async function openJob(id) {
		const seq = ++openSeq;
		state.open = id;
		state.overlay = null;
		overlaySeq++;
		delete $("result").dataset.overlay;
		for (const tr of document.querySelectorAll("#jobs tr"))
			tr.classList.toggle("selected", tr.dataset.id === id);
		const r = await api("GET", "/v1/jobs/" + id);
		if (seq !== openSeq) return;
		const box = $("result");
		box.dataset.id = id;
		delete box.dataset.ready;
		delete box.dataset.live;
		if (r.status !== 200) {
			box.replaceChildren(el("p", { class: "form-error", text: (r.doc && r.doc.detail) || "HTTP " + r.status }));
			return;
		}
		const doc = r.doc;
		if (doc.spec) state.specs.set(doc.id, doc.spec);
		remember(doc);
		const head = el("div", { class: "job-head" },
			el("strong", { text: doc.kind }), " ",
			el("span", { class: "mono", text: doc.id.slice(0, 16), title: doc.id }), " ",
			el("span", { class: "job-status st " + doc.status, text: doc.status + (doc.cached ? " (cached)" : "") }));
		const tools = el("span", { class: "job-tools" });
		const edit = el("button", { type: "button", class: "small", text: "Edit a copy" });
		edit.addEventListener("click", () => { $("preset").value = ""; $("preset-note").textContent = ""; loadSpec(doc.spec); });
		tools.append(edit);
		if (!FINAL.includes(doc.status)) {
			const c = el("button", { type: "button", class: "small danger", text: "Cancel" });
			c.addEventListener("click", () => cancel(id));
			tools.append(c, progressBar(doc));
			watch(id);
		}
		head.append(tools);
		const spec = el("details", { class: "spec" }, el("summary", { text: "spec (canonical)" }),
			el("pre", { text: JSON.stringify(doc.spec, null, 1) }));
		const times = el("p", { class: "note", text: "submitted " + when(doc.created_at) +
			(doc.started_at ? " · started " + when(doc.started_at) : "") +
			(doc.finished_at ? " · finished " + when(doc.finished_at) : "") });
		const parts = [head, times, spec];
		if (doc.status === "failed" || doc.status === "cancelled") {
			const e = doc.error || {};
			parts.push(el("p", { class: "form-error", text: (e.title ? e.title + ": " : "") + (e.detail || doc.status) }));
		}
		state.plots = [];
		if (doc.status !== "done") {
			box.replaceChildren(...parts);
			if (!FINAL.includes(doc.status) && LIVE_KINDS.includes(doc.kind)) {
				const live = el("div", { class: "result-body live" });
				box.append(live);
				liveSweep(id, seq, doc, live);
			}
			return;
		}
		const body = el("div", { class: "result-body" }, el("p", { class: "note", text: "loading the result…" }));
		box.replaceChildren(...parts, body);
		const res = await api("GET", "/v1/jobs/" + id + "/result");
		if (seq !== openSeq) return;
		if (res.status !== 200) {
			body.replaceChildren(el("p", { class: "form-error", text: (res.doc && res.doc.detail) || "HTTP " + res.status }));
			return;
		}
		body.replaceChildren();
		renderResult(body, doc, res.doc);
	}

	/* ---------------- a running sweep, drawn as it grows --------------------------- */

	/* Poll GET /v1/jobs/{id}/partial (from the last next) while the job is the one shown
	 * and has not ended, and draw its finished values whenever more came; the end event
	 * then opens the job again, which draws the result and ends this loop (openSeq). */
	async function liveSweep(id, seq, doc, body) {
		const items = new Map();
		let next = 0, shown = 0;
		while (seq === openSeq) {
			const r = await api("GET", "/v1/jobs/" + id + "/partial?from=" + next);
			if (seq !== openSeq || r.status !== 200 || !r.doc) return;
			for (const it of r.doc.items || []) items.set(it.index, it);
			next = r.doc.next;
			if (items.size > shown) {
				shown = items.size;
				drawLive(body, doc, items);
			}
			if (FINAL.includes(r.doc.status)) return;
			await new Promise((res) => setTimeout(res, LIVE_MS));
		}
	}

	/* The finished values as a result of the kind (the values done so far, in order), so
	 * the result's own drawing serves. */
	function partialResult(doc, items) {
		const its = [...items.values()].sort((a, b) => a.index - b.index);
		const spec = doc.spec || {}, col = (k) => its.map((i) => i[k]);
		if (doc.kind === "bifurcation") {
			const res = { kind: "bifurcation", parameter: spec.parameter, values: col("value"), points: col("points"),
				period: col("period"), winding: col("winding") };
			if (its.every((i) => typeof i.lyapunov_max === "number")) res.lyapunov_max = col("lyapunov_max");
			return res;
		}
		return { kind: "lyapunov", parameter: spec.sweep && spec.sweep.parameter, values: col("value"),
			exponents: col("exponents"), error: col("error"), winding: col("winding") };
	}

	function drawLive(body, doc, items) {
		const spec = doc.spec || {};
		const all = Array.isArray(spec.values) ? spec.values : spec.sweep && Array.isArray(spec.sweep.values) ? spec.sweep.values : [];
		const main = el("div", { class: "plots" });
		state.plots = [];
		if (doc.kind === "bifurcation") renderBifurcation(main, [], doc, partialResult(doc, items));
		else renderLyapunov(main, [], doc, partialResult(doc, items));
		if (all.length > 1)     /* the sweep's whole range, filled in as it runs */
			for (const p of state.plots) {
				p.opts.xRange = [Math.min(...all), Math.max(...all)];
				p.changed();
			}
		body.replaceChildren(el("p", { class: "note live-note", text: "Drawn as it grows: " + items.size +
			(all.length ? " of " + all.length : "") + " values finished (the result replaces it when the job is done)." }), main);
		for (const p of state.plots) p.draw();
		$("result").dataset.live = String(items.size);
	}

	/* ---------------- results ----------------------------------------------------- */

	/* A block of key: value rows of obj (nested objects indented). */
	function kvBlock(title, obj) {
		const dl = el("dl", { class: "kv" });
		const add = (o, depth) => {
			for (const [k, v] of Object.entries(o || {})) {
				if (v === undefined) continue;
				if (v !== null && typeof v === "object" && !Array.isArray(v)) {
					dl.append(el("dt", { class: "d" + depth, text: k }), el("dd", {}));
					add(v, depth + 1);
				} else {
					let t;
					if (typeof v === "number") t = fmt(v);
					else if (Array.isArray(v)) t = v.length > 8 ? "[" + v.length + " values]" : JSON.stringify(v.map((x) => typeof x === "number" ? Number(fmt(x)) : x));
					else t = String(v);
					/* long explanations fold away, so the numbers stay readable */
					const dd = t.length <= 48 ? el("dd", { text: t }) :
						el("dd", { class: "long" }, el("details", {}, el("summary", { text: t.slice(0, 36) + "…" }), t));
					dl.append(el("dt", { class: "d" + depth, text: k }), dd);
				}
			}
		};
		add(obj, 0);
		return el("section", { class: "block " + title.toLowerCase() }, el("h3", { text: title }), dl);
	}

	function nonEmpty(o) {
		return o && typeof o === "object" && Object.keys(o).length > 0;
	}

	function sideBlocks(res, more) {
		const side = el("aside", { class: "side" });
		if (more) side.append(...more);
		if (res.accuracy) side.append(kvBlock("Accuracy", res.accuracy));
		if (res.cost) side.append(kvBlock("Cost", res.cost));
		return side;
	}

	function plotBox(parent, opts) {
		const holder = el("div", { class: "plot-holder" + (opts.tall ? " tall" : "") });
		parent.append(holder);
		const p = new Plot(holder, opts);
		state.plots.push(p);
		return p;
	}

	function columns(rows, k) {
		const out = new Float64Array(rows.length);
		for (let i = 0; i < rows.length; i++) out[i] = rows[i][k];
		return out;
	}

	const NAMES = ["alpha_dot", "beta", "beta_dot"];

	function wrapAngle(b) {
		const t = 2 * Math.PI;
		let w = b - t * Math.floor((b + Math.PI) / t);
		if (w <= -Math.PI) w += t;
		return w;
	}

	function selectBox(label, options, value, onchange) {
		const s = el("select", {}, ...options.map(([v, t]) => new Option(t, v)));
		s.value = value;
		s.addEventListener("change", () => onchange(s.value));
		return el("label", { class: "inline" }, label + " ", s);
	}

	function renderResult(box, doc, res) {
		const kind = res.kind || doc.kind;
		const main = el("div", { class: "plots" });
		const side = [];
		if (kind === "basin" && window.GbBasin) window.GbBasin.render(main, side, doc, res, window.gimbalDashboard);
		else if (kind === "simulate") renderSimulate(main, side, doc, res);
		else if (kind === "bifurcation") renderBifurcation(main, side, doc, res);
		else if (kind === "lyapunov") renderLyapunov(main, side, doc, res);
		else if (kind === "stability") renderStability(main, side, doc, res);
		else if (kind === "ihb") renderIhb(main, side, doc, res);
		else if (kind === "control") renderControl(main, side, doc, res);
		else main.append(el("pre", { class: "raw", text: JSON.stringify(res, null, 1).slice(0, 20000) }));
		const dl = el("button", { type: "button", class: "small", text: "Download result JSON" });
		dl.addEventListener("click", () => download(new Blob([JSON.stringify(res)], { type: "application/json" }),
			kind + "-" + doc.id.slice(0, 12) + ".json"));
		box.append(el("div", { class: "result-grid" }, main, sideBlocks(res, side)), el("p", {}, dl));
		for (const p of state.plots) p.draw();
		$("result").dataset.ready = kind;
	}

	/*
	 * Units. The model is dimensionless (MODEL.md): tau = omega_n t, the forcing period
	 * T = 2 pi / eta in tau; angles in rad, rates in rad per unit tau; gamma is the
	 * support's acceleration amplitude in g0; exponents are per unit tau.
	 */
	const UNIT = { alpha_dot: "rad / tau", beta: "rad", beta_dot: "rad / tau", tau: "dimensionless time",
		gamma: "g0", eta: "omega / omega_n", k1: "k1 / omega_n", k2: "k2 / omega_n",
		"torque.value": "m, dimensionless", "torque.amplitude": "m, dimensionless", "torque.omega": "1 / tau" };
	function withUnit(name, extra) {
		const u = UNIT[name];
		return name + (extra ? " " + extra : "") + (u ? " [" + u + "]" : "");
	}
	const EXP_UNIT = "lambda [1 / tau]";

	/* Lines printed under an exported plot: the job, its key parameters, the model's
	 * parameters, the integrator, the units. */
	function captionOf(doc, extra) {
		const spec = doc.spec || {}, m = spec.model || {};
		const model = Object.entries(m).filter(([, v]) => typeof v !== "object").map(([k, v]) => k + " " + fmt(v)).join(", ");
		const it = spec.integrator ? Object.entries(spec.integrator).map(([k, v]) => k + " " + (typeof v === "number" ? fmt(v) : v)).join(", ") : "";
		return [
			"gimbal " + doc.kind + " job " + doc.id.slice(0, 12) + ": " + keyParams(doc.kind, spec),
			model ? "model: " + model : "",
			it ? "integrator: " + it : "",
			extra || "",
			"units: tau = omega_n t (dimensionless), T = 2 pi / eta = " + fmt(2 * Math.PI / (m.eta || 0.12)) +
				"; angles rad, rates rad / tau, exponents 1 / tau, gamma in g0",
		];
	}

	/* Colours of periods 1, 2, 4, 8, other and none (chaos or not settled). */
	const PERIOD_PALETTE = ["#0b3d91", "#1a7f37", "#bf8700", "#8250df", "#0a7ea4", "#cf222e"];
	const PERIOD_NAMES = ["1T", "2T", "4T", "8T", "other period", "no period"];
	function periodClass(p) {
		return p === 1 ? 0 : p === 2 ? 1 : p === 4 ? 2 : p === 8 ? 3 : p > 0 ? 4 : 5;
	}
	/* Colours of the winding per period: +1 (R+), -1 (R-), other. */
	const WIND_PALETTE = ["#0b3d91", "#cf222e", "#8c959f"];
	const WIND_NAMES = ["winding +1 (R+)", "winding -1 (R-)", "other winding"];
	function windClass(w) {
		return Math.abs(w - 1) < 0.01 ? 0 : Math.abs(w + 1) < 0.01 ? 1 : 2;
	}

	/* The simulate spec of a run at parameter value v from state x0 (a point of a diagram):
	 * 200 forcing periods dropped, 20 kept at 200 samples a period, dop853 at 1e-9. */
	function simulateSpecAt(spec, pname, v, x0) {
		const model = Object.assign({}, (spec && spec.model) || {});
		model[pname] = v;
		const T = 2 * Math.PI / (model.eta || 0.12);
		return { kind: "simulate", model, initial: x0.map((x) => Number(x.toPrecision(12))), transient: 200 * T, t_end: 220 * T,
			integrator: { method: "dop853", rtol: 1e-9, atol: 1e-11 }, output: { max_points: 4000 } };
	}

	/* A click on a diagram at parameter value x: a bar offering a simulate job there,
	 * started from the state of the computed value nearest x (states(i) of values[i]). */
	function pickHandler(doc, pname, values, states) {
		return (x, y, plot, px, py) => {
			if (!values.length) return;
			let best = 0;
			for (let i = 1; i < values.length; i++) if (Math.abs(values[i] - x) < Math.abs(values[best] - x)) best = i;
			const x0 = states(best);
			if (!x0) return;
			const v = values[best];
			const spec = simulateSpecAt(doc.spec, pname, v, x0);
			const run = el("button", { type: "button", class: "small", text: "Simulate here" });
			run.addEventListener("click", () => submitSpec(spec, run));
			const form = el("button", { type: "button", class: "small", text: "Into the form" });
			form.addEventListener("click", () => { $("preset").value = ""; loadSpec(spec); plot.pick.hidden = true; });
			const close = el("button", { type: "button", class: "small", text: "x" });
			close.addEventListener("click", () => { plot.pick.hidden = true; });
			plot.showPick(px, py, el("span", { text: pname + " = " + fmt(v) + " (the computed value nearest the click) " }), run, form, close);
		};
	}

	/* Submit spec as a job and open it (the pick bar's button, the views). */
	async function submitSpec(spec, button) {
		if (button) button.disabled = true;
		try {
			const r = await api("POST", "/v1/jobs", spec);
			if (r.status === 200 || r.status === 202) {
				remember(r.doc);
				watch(r.doc.id);
				openJob(r.doc.id);
				refreshList();
				return r.doc;
			}
			alert((r.doc && r.doc.detail) || "HTTP " + r.status);
		} finally {
			if (button) button.disabled = false;
		}
		return null;
	}

	/* Samples per forcing period of a simulate result. */
	function samplesPerPeriod(doc, res) {
		const t = res.t || [], m = (doc.spec && doc.spec.model) || {};
		if (t.length < 2) return 0;
		return (t.length - 1) / ((t[t.length - 1] - t[0]) / (2 * Math.PI / (m.eta || 0.12)));
	}

	function renderSimulate(main, side, doc, res) {
		const t = res.t || [], x = res.x || [], P = res.poincare || [];
		const thHolder = el("div", {}), ctl = el("div", { class: "plot-controls" }), holder = el("div", {}), pmHolder = el("div", {});
		main.append(ctl, thHolder, holder, pmHolder);
		const spp = samplesPerPeriod(doc, res);
		/* below about 60 samples a period the chords between samples cross and a periodic
		 * orbit looks chaotic: draw the section points alone unless asked */
		let cx = 1, cy = 2, wrap = true, traj = spp >= 60;
		const history = () => {
			thHolder.replaceChildren();
			state.plots = state.plots.filter((p) => p.kind !== "history");
			const th = plotBox(thHolder, { title: "Time history", xlabel: withUnit("tau"), ylabel: "state [rad, rad / tau]",
				file: "time-history-" + doc.id.slice(0, 8), caption: () => captionOf(doc) });
			th.kind = "history";
			NAMES.forEach((n, k) => {
				const y = columns(x, k);
				if (k === 1 && wrap)
					for (let i = 0; i < y.length; i++) y[i] = wrapAngle(y[i]);
				if (k === 1 && wrap)
					for (let i = 1; i < y.length; i++) if (Math.abs(y[i] - y[i - 1]) > Math.PI) y[i - 1] = NaN;
				th.add({ name: n + (k === 1 && wrap ? " (wrapped)" : ""), kind: "line", x: t, y, color: COLORS[k] });
			});
			th.draw();
		};
		const f = (k) => (rows) => {
			const c = columns(rows, k);
			if (k === 1 && wrap)
				for (let i = 0; i < c.length; i++) c[i] = wrapAngle(c[i]);
			return c;
		};
		const axis = (k) => withUnit(NAMES[k], k === 1 && wrap ? "(wrapped)" : "");
		const pt = res.poincare_t || [];
		const phase = () => {
			holder.replaceChildren();
			state.plots = state.plots.filter((p) => p.kind !== "phase");
			const pp = plotBox(holder, { title: traj ? "Phase portrait and Poincaré section" : "Poincaré section (trajectory hidden: " +
				fmt(spp) + " samples a period)", xlabel: axis(cx), ylabel: axis(cy), tall: true, file: "phase-" + doc.id.slice(0, 8),
				caption: () => captionOf(doc, fmt(spp) + " samples per forcing period") });
			pp.kind = "phase";
			if (traj) {
				const X = f(cx)(x), Y = f(cy)(x);
				if (wrap && (cx === 1 || cy === 1))
					for (let i = 1; i < X.length; i++)
						if (Math.abs(X[i] - X[i - 1]) > Math.PI || Math.abs(Y[i] - Y[i - 1]) > Math.PI) { X[i - 1] = NaN; }
				pp.add({ name: "trajectory", kind: "line", x: X, y: Y, color: "#8c959f", width: 0.8, monotoneX: false });
			}
			pp.add({ name: "Poincaré (tau = nT)", kind: "points", x: f(cx)(P), y: f(cy)(P), color: "#cf222e", size: 5,
				label: (i) => pt[i] !== undefined ? "tau = " + fmt(pt[i]) : "" });
			pp.draw();
		};
		/* the Poincaré map on its own: beta_n+1 against beta_n (the return map) */
		const pmap = () => {
			pmHolder.replaceChildren();
			state.plots = state.plots.filter((p) => p.kind !== "pmap");
			if (P.length < 2) return;
			const b = f(cy)(P);
			const pm = plotBox(pmHolder, { title: "Poincaré map of " + NAMES[cy] + ": value at (n+1) T against value at n T",
				xlabel: withUnit(NAMES[cy], "(n T)"), ylabel: withUnit(NAMES[cy], "((n+1) T)"), file: "poincare-map-" + doc.id.slice(0, 8),
				caption: () => captionOf(doc) });
			pm.kind = "pmap";
			const X = b.slice(0, b.length - 1), Y = b.slice(1);
			let lo = Infinity, hi = -Infinity;
			for (const v of b) { if (v < lo) lo = v; if (v > hi) hi = v; }
			pm.add({ name: "identity", kind: "line", x: [lo, hi], y: [lo, hi], color: "#8c959f", width: 0.8, dash: [4, 3] });
			pm.add({ name: "(x_n, x_n+1)", kind: "points", x: X, y: Y, color: "#cf222e", size: 4,
				label: (i) => pt[i] !== undefined ? "n T = " + fmt(pt[i]) : "" });
			pm.draw();
		};
		const opts = NAMES.map((n, k) => [String(k), n]);
		ctl.append(el("span", { class: "inline", text: "phase portrait:" }), selectBox("x", opts, String(cx), (v) => { cx = Number(v); phase(); }),
			selectBox("y", opts, String(cy), (v) => { cy = Number(v); phase(); pmap(); }));
		const wcb = el("input", { type: "checkbox" });
		wcb.checked = wrap;
		wcb.addEventListener("change", () => { wrap = wcb.checked; history(); phase(); pmap(); });
		ctl.append(el("label", { class: "inline" }, wcb, " wrap beta into (-pi, pi]"));
		const tcb = el("input", { type: "checkbox", class: "show-trajectory" });
		tcb.checked = traj;
		tcb.addEventListener("change", () => { traj = tcb.checked; phase(); });
		ctl.append(el("label", { class: "inline", title: fmt(spp) + " samples per forcing period" }, tcb, " trajectory (" + fmt(Math.round(spp)) + " samples / T)"));
		history();
		phase();
		pmap();
		const sp = res.spectrum;
		if (sp && sp.f_eta && sp.psd) {
			const cname = sp.component_name || NAMES[sp.component] || "x" + (sp.component + 1);
			const u = UNIT[cname] ? "(" + UNIT[cname] + ")^2 tau" : "";
			const ps = plotBox(main, { title: "Power spectrum of " + cname + " (Welch)",
				xlabel: "frequency / (eta / 2 pi) [multiples of the forcing frequency]", ylabel: "PSD" + (u ? " [" + u + "]" : ""),
				logY: true, logX: true, logToggle: true, file: "spectrum-" + doc.id.slice(0, 8), caption: () => captionOf(doc) });
			ps.add({ name: "PSD", kind: "line", x: sp.f_eta, y: sp.psd, color: COLORS[0],
				label: (i) => "f = " + fmt(sp.f[i]) + " cycles/tau" });
			const s = {};
			for (const k of Object.keys(sp))
				if (!Array.isArray(sp[k]) || sp[k].length <= 8) s[k] = sp[k];
			side.push(kvBlock("Spectrum", s));
		}
		const info = { samples: t.length, samples_per_period: Number(fmt(spp)), poincare_points: P.length };
		side.push(kvBlock("Run", info));
		if (nonEmpty(res.invariants)) side.push(kvBlock("Invariants", res.invariants));
	}

	/* The section points of a bifurcation result as arrays for a points series. */
	function diagramPoints(res, comp) {
		const v = res.values || [], pts = res.points || [];
		let n = 0;
		for (const row of pts) n += row.length;
		const X = new Float64Array(n), Y = new Float64Array(n), I = new Int32Array(n);
		let k = 0;
		pts.forEach((row, i) => {
			for (const s of row) { X[k] = v[i]; Y[k] = s[comp]; I[k] = i; k++; }
		});
		return { X, Y, I, n };
	}

	function renderBifurcation(main, side, doc, res) {
		const v = res.values || [], pts = res.points || [], per = res.period || [], wind = res.winding || [];
		let comp = 1, colorBy = "period";
		const ctl = el("div", { class: "plot-controls" });
		const holder = el("div", {});
		main.append(ctl, holder);
		const pname = res.parameter || "gamma";
		const pick = pickHandler(doc, pname, v, (i) => pts[i] && pts[i].length ? pts[i][pts[i].length - 1] : null);
		const draw = () => {
			holder.replaceChildren();
			state.plots = state.plots.filter((p) => p.kind !== "bif");
			const { X, Y, I, n } = diagramPoints(res, comp);
			const p = plotBox(holder, { title: "Bifurcation diagram (" + n + " section points; click a value to simulate there)",
				xlabel: withUnit(pname), ylabel: withUnit(NAMES[comp], comp === 1 ? "on the section" : ""), tall: true,
				file: "bifurcation-" + doc.id.slice(0, 8), onPick: pick, caption: () => captionOf(doc, "colour: " + colorBy),
				csv: () => {
					const rows = [pname + ",point," + NAMES.join(",") + ",period,winding"];
					pts.forEach((row, i) => row.forEach((s, j) => rows.push([v[i], j, s[0], s[1], s[2], per[i], wind[i]].join(","))));
					return rows.join("\n") + "\n";
				} });
			p.kind = "bif";
			const series = { name: "", kind: "points", x: X, y: Y, color: "#0b3d91", size: 1.8,
				label: (j) => "period " + (per[I[j]] || "none") + ", winding " + fmt(wind[I[j]] || 0) +
					(per[I[j]] && res.winding_denominator ? " (" + res.winding_numerator[I[j]] + "/" +
						res.winding_denominator[I[j]] + ")" : "") };
			if (colorBy !== "single") {
				const cls = new Uint8Array(n), used = new Set();
				const of = colorBy === "period" ? (i) => periodClass(per[i]) : (i) => windClass(wind[i]);
				for (let j = 0; j < n; j++) { cls[j] = of(I[j]); used.add(cls[j]); }
				const pal = colorBy === "period" ? PERIOD_PALETTE : WIND_PALETTE, names = colorBy === "period" ? PERIOD_NAMES : WIND_NAMES;
				Object.assign(series, { cls, palette: pal,
					legendItems: pal.map((c, k) => ({ name: names[k], color: c })).filter((_, k) => used.has(k)) });
			}
			p.add(series);
			p.draw();
		};
		ctl.append(selectBox("y", NAMES.map((n, k) => [String(k), n]), "1", (s) => { comp = Number(s); draw(); }),
			selectBox("colour by", [["period", "period"], ["winding", "attractor (winding)"], ["single", "one colour"]], colorBy,
				(s) => { colorBy = s; draw(); }));
		draw();
		if (res.lyapunov_max) {
			const lp = plotBox(main, { title: "Largest Lyapunov exponent (bars: +- its error)", xlabel: withUnit(pname), ylabel: EXP_UNIT,
				file: "lyapunov-max-" + doc.id.slice(0, 8), onPick: pick, caption: () => captionOf(doc) });
			lp.add({ name: "zero", kind: "line", x: [Math.min(...v), Math.max(...v)], y: [0, 0], color: "#8c959f", width: 0.8 });
			lp.add({ name: "lambda_1", kind: "line", x: v, y: res.lyapunov_max, color: COLORS[1] });
			if (res.lyapunov_max_error)
				lp.add({ name: "", kind: "errors", x: v, y: res.lyapunov_max, e: res.lyapunov_max_error, color: COLORS[1], width: 0.8 });
			lp.add({ name: "", kind: "points", x: v, y: res.lyapunov_max, color: COLORS[1], size: 3,
				label: (i) => res.lyapunov_max_error ? "± " + fmt(res.lyapunov_max_error[i]) : "" });
		}
		/* runs of equal period */
		const runs = [];
		for (let i = 0; i < v.length; i++) {
			if (runs.length && runs[runs.length - 1].period === per[i]) runs[runs.length - 1].to = v[i];
			else runs.push({ from: v[i], to: v[i], period: per[i] });
		}
		const tbl = el("table", { class: "small-table" }, el("tr", {}, el("th", { text: pname }), el("th", { text: "period" })));
		for (const r of runs.slice(0, 60))
			tbl.append(el("tr", {}, el("td", { text: fmt(r.from) + (r.to !== r.from ? " .. " + fmt(r.to) : "") }),
				el("td", { text: r.period ? r.period + "T" : "none" })));
		side.push(el("section", { class: "block" }, el("h3", { text: "Periods" }), tbl));
	}

	function renderLyapunov(main, side, doc, res) {
		const ex = res.exponents || [], er = res.error || [];
		if (Array.isArray(res.values)) {
			const v = res.values, pname = res.parameter || "gamma";
			const spec = doc.spec || {};
			/* a follow sweep carries no states: a click simulates from the job's start */
			const pick = pickHandler(doc, pname, v, () => Array.isArray(spec.initial) ? spec.initial : null);
			const p = plotBox(main, { title: "Lyapunov exponents (bars: +- their errors)", xlabel: withUnit(pname), ylabel: EXP_UNIT, tall: true,
				file: "lyapunov-" + doc.id.slice(0, 8), onPick: pick, caption: () => captionOf(doc),
				csv: () => {
					const rows = [pname + ",lambda1,lambda2,lambda3,err1,err2,err3,winding"];
					v.forEach((g, i) => rows.push([g, ...ex[i], ...(er[i] || []), (res.winding || [])[i]].join(",")));
					return rows.join("\n") + "\n";
				} });
			p.add({ name: "zero", kind: "line", x: [Math.min(...v), Math.max(...v)], y: [0, 0], color: "#8c959f", width: 0.8 });
			for (let k = 0; k < 3; k++) {
				const y = ex.map((r) => r[k]);
				p.add({ name: "lambda_" + (k + 1), kind: "line", x: v, y, color: COLORS[k] });
				p.add({ name: "", kind: "errors", x: v, y, e: er.map((r) => (r || [])[k]), color: COLORS[k], width: 0.8 });
				p.add({ name: "", kind: "points", x: v, y, color: COLORS[k], size: 3,
					label: (i) => "± " + fmt((er[i] || [])[k]) + ", winding " + fmt((res.winding || [])[i] || 0) });
			}
			/* the largest alone, where its error bars can be seen */
			const lp = plotBox(main, { title: "Largest exponent with its error", xlabel: withUnit(pname), ylabel: EXP_UNIT,
				file: "lyapunov-max-" + doc.id.slice(0, 8), onPick: pick, caption: () => captionOf(doc) });
			const y0 = ex.map((r) => r[0]);
			lp.add({ name: "zero", kind: "line", x: [Math.min(...v), Math.max(...v)], y: [0, 0], color: "#8c959f", width: 0.8 });
			lp.add({ name: "lambda_1", kind: "line", x: v, y: y0, color: COLORS[0] });
			lp.add({ name: "", kind: "errors", x: v, y: y0, e: er.map((r) => (r || [])[0]), color: COLORS[0], width: 1 });
		} else {
			const tbl = el("table", { class: "small-table" }, el("tr", {}, el("th", { text: "" }), el("th", { text: "exponent [1 / tau]" }),
				el("th", { text: "± error" })));
			ex.forEach((x, k) => tbl.append(el("tr", {}, el("td", { text: "lambda_" + (k + 1) }), el("td", { text: fmt(x) }),
				el("td", { text: fmt(er[k]) }))));
			main.append(el("section", { class: "block" }, el("h3", { text: "Lyapunov spectrum" }), tbl,
				el("p", { class: "note", text: "winding " + fmt(Number(res.winding) || 0) + " turns of beta per period" })));
		}
		if (res.sum_rule && !Array.isArray(res.sum_rule.sum)) side.push(kvBlock("Sum rule", res.sum_rule));
	}

	function complexText(z) {
		return Array.isArray(z) ? fmt(z[0]) + (z[1] ? (z[1] > 0 ? " + " : " - ") + fmt(Math.abs(z[1])) + "i" : "") : fmt(z);
	}

	const Q_COLORS = { 1: "#0b3d91", 2: "#1a7f37", 4: "#bf8700", 8: "#8250df" };

	/*
	 * The series of a continuation's branches in component comp: per branch its stable
	 * runs solid and its unstable runs dashed (one line per section state, q of them),
	 * then the folds and period doublings as labelled marks. color: one colour for all
	 * (an overlay) or null (by q).
	 */
	function branchSeries(res, comp, color, prefix) {
		const out = [], all = [res.branch].concat(res.branches || []).filter((b) => b);
		const seen = new Set();
		all.forEach((b) => {
			const c = color || Q_COLORS[b.q] || "#0a7ea4";
			for (const stable of [true, false]) {
				/* a segment between two points is solid when both are stable, dashed
				 * otherwise; the segments of one style form one line, broken by NaN */
				for (let j = 0; j < b.q; j++) {
					const X = [], Y = [], y = (i) => b.section[i][j] ? b.section[i][j][comp] : NaN;
					let last = -2;
					for (let i = 0; i + 1 < b.points; i++) {
						if ((b.stable[i] && b.stable[i + 1]) !== stable) continue;
						if (last !== i) {
							if (X.length) { X.push(NaN); Y.push(NaN); }
							X.push(b.parameter[i]); Y.push(y(i));
						}
						X.push(b.parameter[i + 1]); Y.push(y(i + 1));
						last = i + 1;
					}
					if (!X.length) continue;
					const key = (prefix || "") + b.q + "T " + (stable ? "stable" : "unstable");
					const name = j === 0 && !seen.has(key) ? key : "";
					if (name) seen.add(key);
					out.push({ name, kind: "line", x: X, y: Y, color: c, width: stable ? 1.8 : 1.2, dash: stable ? null : [5, 4],
						monotoneX: false, label: () => b.q + "T branch, " + (stable ? "stable" : "unstable") });
				}
			}
		});
		const bif = res.bifurcations || [];
		if (bif.length) {
			const short = { fold: "fold", period_doubling: "PD", branch_point: "BP" };
			out.push({ name: prefix ? "" : "folds and period doublings (PD)", kind: "marks", color: "#cf222e", size: 5,
				x: bif.map((f) => f.parameter), y: bif.map((f) => f.section && f.section[0] ? f.section[0][comp] : NaN),
				text: bif.map((f) => (short[f.type] || f.type) + " " + fmt(Number(f.parameter.toFixed(4))) + (f.located ? "" : "?")),
				label: (i) => bif[i].type + " at " + fmt(bif[i].parameter) + " on the " + bif[i].q + "T branch, multiplier " +
					complexText(bif[i].multiplier) + (bif[i].located ? "" : " (not located)") });
		}
		return out;
	}

	/* A continuation's branch diagram, its largest multiplier, its bifurcations' table. */
	function renderBranches(main, side, doc, res) {
		const cont = (doc.spec && doc.spec.continuation) || {}, pname = cont.parameter || "gamma";
		let comp = 1;
		const ctl = el("div", { class: "plot-controls" }), holder = el("div", {});
		main.append(ctl, holder);
		const all = [res.branch].concat(res.branches || []).filter((b) => b);
		const values = [], states = [];
		for (const b of all) for (let i = 0; i < b.points; i++) { values.push(b.parameter[i]); states.push(b.section[i][0]); }
		const pick = pickHandler(doc, pname, values, (i) => states[i]);
		const draw = () => {
			holder.replaceChildren();
			state.plots = state.plots.filter((p) => p.kind !== "branches");
			const p = plotBox(holder, { title: "Branch diagram (continuation): stable solid, unstable dashed", xlabel: withUnit(pname),
				ylabel: withUnit(NAMES[comp], "on the section"), tall: true, file: "branches-" + doc.id.slice(0, 8), onPick: pick,
				caption: () => captionOf(doc, "branches by pseudo-arclength continuation on the " + (cont.on || "shooting") + " equations"),
				csv: () => {
					const rows = ["branch,q,point,j," + pname + "," + NAMES.join(",") + ",stable,max_multiplier"];
					all.forEach((b, k) => { for (let i = 0; i < b.points; i++) b.section[i].forEach((x, j) =>
						rows.push([k, b.q, i, j, b.parameter[i], x[0], x[1], x[2], b.stable[i], b.max_multiplier[i]].join(","))); });
					return rows.join("\n") + "\n";
				} });
			p.kind = "branches";
			for (const s of branchSeries(res, comp, null)) p.add(s);
			p.draw();
		};
		ctl.append(selectBox("y", NAMES.map((n, k) => [String(k), n]), "1", (s) => { comp = Number(s); draw(); }));
		draw();
		const mp = plotBox(main, { title: "Largest Floquet multiplier |mu| along the branches", xlabel: withUnit(pname), ylabel: "max |mu|",
			logY: true, file: "branch-multipliers-" + doc.id.slice(0, 8), caption: () => captionOf(doc) });
		mp.add({ name: "|mu| = 1", kind: "line", x: [Math.min(...values), Math.max(...values)], y: [1, 1], color: "#8c959f", width: 0.8, dash: [4, 3] });
		for (const b of all)
			mp.add({ name: b.q + "T", kind: "line", x: b.parameter, y: b.max_multiplier, color: Q_COLORS[b.q] || "#0a7ea4", monotoneX: false });
		const tbl = el("table", { class: "small-table bifurcations" }, el("tr", {}, el("th", { text: "type" }), el("th", { text: pname }),
			el("th", { text: "on" }), el("th", { text: "located" })));
		for (const f of res.bifurcations || [])
			tbl.append(el("tr", {}, el("td", { text: f.type.replace("_", " ") }), el("td", { text: fmt(f.parameter) }),
				el("td", { text: f.q + "T" }), el("td", { text: f.located ? "yes" : "no" })));
		side.push(el("section", { class: "block" }, el("h3", { text: "Bifurcations" }), tbl));
	}

	/* A periodic solution: its orbit over q T with the section points, its harmonics. */
	function renderIhb(main, side, doc, res) {
		if (res.branch) renderBranches(main, side, doc, res);
		const orbit = (res.orbit && res.orbit.x) || [], S = res.section || [];
		const n = orbit.length, tauEnd = (res.orbit && res.orbit.tau_end) || 0;
		const tau = Float64Array.from({ length: n }, (_, i) => n > 1 ? tauEnd * i / (n - 1) : 0);
		if (n > 2) {
			const th = plotBox(main, { title: "Periodic solution over " + (res.q || 1) + " T", xlabel: withUnit("tau"), ylabel: "state [rad, rad / tau]",
				file: "ihb-orbit-" + doc.id.slice(0, 8), caption: () => captionOf(doc) });
			NAMES.forEach((nm, k) => {
				const y = columns(orbit, k);
				if (k === 1) for (let i = 0; i < n; i++) y[i] = wrapAngle(y[i]);
				if (k === 1) for (let i = 1; i < n; i++) if (Math.abs(y[i] - y[i - 1]) > Math.PI) y[i - 1] = NaN;
				th.add({ name: nm + (k === 1 ? " (wrapped)" : ""), kind: "line", x: tau, y, color: COLORS[k] });
			});
		}
		const pp = plotBox(main, { title: "Phase portrait and its section points", xlabel: withUnit("beta", "(wrapped)"), ylabel: withUnit("beta_dot"),
			tall: !res.branch, file: "ihb-phase-" + doc.id.slice(0, 8), caption: () => captionOf(doc) });
		const X = columns(orbit, 1).map(wrapAngle), Y = columns(orbit, 2);
		for (let i = 1; i < X.length; i++) if (Math.abs(X[i] - X[i - 1]) > Math.PI) X[i - 1] = NaN;
		if (n > 2) pp.add({ name: res.method || "ihb", kind: "line", x: X, y: Y, color: "#8c959f", monotoneX: false });
		pp.add({ name: "section (tau = nT)", kind: "points", x: columns(S, 1).map(wrapAngle), y: columns(S, 2), color: "#cf222e", size: 6 });
		const c = res.coefficients;
		if (c && Array.isArray(c.x2) && c.x2.length > 2) {
			const amp = (a) => { const out = []; for (let k = 1; 2 * k < a.length; k++) out.push(Math.hypot(a[2 * k - 1], a[2 * k])); return out; };
			const hp = plotBox(main, { title: "Harmonic amplitudes (of eta / q)", xlabel: "harmonic k", ylabel: "amplitude [rad, rad / tau]", logY: true,
				logToggle: true, file: "ihb-harmonics-" + doc.id.slice(0, 8), caption: () => captionOf(doc) });
			for (const [nm, key, col] of [["x1", "x1", COLORS[0]], ["x2", "x2", COLORS[1]]])
				if (Array.isArray(c[key])) {
					const a = amp(c[key]);
					hp.add({ name: nm, kind: "points", x: a.map((_, k) => k + 1), y: a, color: col, size: 3 });
				}
		}
		const tbl = el("table", { class: "small-table" });
		tbl.append(el("tr", {}, el("th", { text: "Floquet multipliers" }), el("td", { text: (res.floquet_multipliers || []).map(complexText).join(", ") })),
			el("tr", {}, el("th", { text: "stable (monodromy)" }), el("td", { text: String(res.stable) })));
		if (res.hill)
			tbl.append(el("tr", {}, el("th", { text: "Hill" }), el("td", { text: res.hill.map(complexText).join(", ") })),
				el("tr", {}, el("th", { text: "stable (Hill)" }), el("td", { text: String(res.hill_stable) })));
		main.append(el("section", { class: "block" }, el("h3", { text: "Stability of the solution" }), tbl));
		side.push(kvBlock("Solution", { method: res.method, q: res.q, winding: res.winding, residual: res.residual,
			iterations: res.iterations, truncation_error: res.truncation_error, truncation_error_halving: res.truncation_error_halving }));
	}

	function renderStability(main, side, doc, res) {
		for (const e of res.equilibria || []) {
			const tbl = el("table", { class: "small-table" });
			const cx = (z) => Array.isArray(z) ? fmt(z[0]) + (z[1] ? (z[1] > 0 ? " + " : " - ") + fmt(Math.abs(z[1])) + "i" : "") : fmt(z);
			tbl.append(el("tr", {}, el("th", { text: "eigenvalues (unforced)" }), el("td", { text: (e.eigenvalues || []).map(cx).join(", ") })),
				el("tr", {}, el("th", { text: "verdict" }), el("td", { text: e.verdict })),
				el("tr", {}, el("th", { text: "Lyapunov function" }), el("td", { text: e.lyapunov_function ? e.lyapunov_function.verdict : "" })),
				el("tr", {}, el("th", { text: "Floquet multipliers" }), el("td", { text: (e.floquet_multipliers || []).map(cx).join(", ") })),
				el("tr", {}, el("th", { text: "forced verdict" }), el("td", { text: e.forced_verdict })));
			main.append(el("section", { class: "block" }, el("h3", { text: e.name + " " + JSON.stringify(e.state) }), tbl,
				e.lyapunov_function && e.lyapunov_function.argument ? el("p", { class: "note", text: e.lyapunov_function.argument }) : null));
		}
		const ch = res.chart;
		if (ch && ch.gamma && ch.eta && ch.modulus_max) {
			const byEta = ch.eta.length === 1;
			const names = Object.keys(ch.modulus_max);
			if (byEta) {
				const p = plotBox(main, { title: "Largest Floquet multiplier modulus (eta = " + fmt(ch.eta[0]) + ")",
					xlabel: withUnit("gamma"), ylabel: "max |mu|", logY: true, file: "stability-chart-" + doc.id.slice(0, 8) });
				p.add({ name: "|mu| = 1", kind: "line", x: [ch.gamma[0], ch.gamma[ch.gamma.length - 1]], y: [1, 1], color: "#8c959f", width: 0.8 });
				names.forEach((n, k) => p.add({ name: n, kind: "line", x: ch.gamma, y: ch.modulus_max[n].map((r) => r[0]), color: COLORS[k] }));
			} else {
				names.forEach((n) => {
					const p = plotBox(main, { title: "Forced verdict, " + n + " (red unstable, green stable, grey marginal)",
						xlabel: withUnit("gamma"), ylabel: withUnit("eta"), file: "stability-" + n + "-" + doc.id.slice(0, 8) });
					for (const [val, color] of [[1, "#cf222e"], [-1, "#1a7f37"], [0, "#8c959f"]]) {
						const X = [], Y = [];
						ch.verdict[n].forEach((row, i) => row.forEach((vv, j) => { if (vv === val) { X.push(ch.gamma[i]); Y.push(ch.eta[j]); } }));
						p.add({ name: "", kind: "points", x: X, y: Y, color, size: 6 });
					}
				});
			}
		}
	}

	/* ---------------- control ---------------------------------------------------- */

	/*
	 * A control job (CONTROL.md; api/control.c). Single run: the uncontrolled and the
	 * controlled run overlaid (time history of beta_dot with the switch-on marked, section
	 * points), the control signal, the effort per period over time (log scale: it falls
	 * towards zero when the orbit is reached), the exponents before and after with their
	 * errors, the judgement with its checks, and the strategy's own block (target orbit,
	 * adapted parameter, switching fraction). Scan mode: the largest exponent against the
	 * strategy parameter with its error bars (Figs 18, 19) and the effort beside it.
	 */
	function renderControl(main, side, doc, res) {
		const spec = doc.spec || {}, st = spec.strategy || {};
		const T = res.period || 2 * Math.PI / ((spec.model || {}).eta || 0.12);
		const cap = () => captionOf(doc, "strategy " + JSON.stringify(st));
		/* null (no exponent: a relay, a row not run) as NaN, which the plots skip */
		const num = (a) => Array.isArray(a) ? a.map((x) => x === null ? NaN : x) : a;
		if (res.scan && Array.isArray(res.scan.values)) {
			const sc = Object.assign({}, res.scan, { exponent: num(res.scan.exponent), exponent_error: num(res.scan.exponent_error),
				effort_rms: num(res.scan.effort_rms) });
			const v = sc.values, pname = (spec.scan && spec.scan.parameter) || sc.parameter || "value";
			const p = plotBox(main, { title: "Largest Lyapunov exponent against " + pname + " (" + (st.type || "") + "; bars: +- error)",
				xlabel: pname + " (strategy)", ylabel: EXP_UNIT, tall: true, file: "control-scan-" + doc.id.slice(0, 8), caption: cap,
				csv: () => ["value,exponent,exponent_error,effort_rms"].concat(v.map((x, i) =>
					[x, (sc.exponent || [])[i], (sc.exponent_error || [])[i], (sc.effort_rms || [])[i]].join(","))).join("\n") + "\n" });
			p.kind = "control-scan";
			p.add({ name: "zero", kind: "line", x: [Math.min(...v), Math.max(...v)], y: [0, 0], color: "#8c959f", width: 0.8 });
			if (sc.exponent) {
				p.add({ name: "lambda_1", kind: "line", x: v, y: sc.exponent, color: COLORS[1] });
				if (sc.exponent_error) p.add({ name: "", kind: "errors", x: v, y: sc.exponent, e: sc.exponent_error, color: COLORS[1], width: 0.8 });
				p.add({ name: "", kind: "points", x: v, y: sc.exponent, color: COLORS[1], size: 3,
					label: (i) => (sc.exponent_error ? "± " + fmt(sc.exponent_error[i]) : "") });
			}
			if (sc.effort_rms) {
				const e = plotBox(main, { title: "Control effort (RMS over the last periods) against " + pname, xlabel: pname + " (strategy)",
					ylabel: "effort RMS", logY: true, logToggle: true, file: "control-scan-effort-" + doc.id.slice(0, 8), caption: cap });
				e.add({ name: "effort RMS", kind: "line", x: v, y: sc.effort_rms, color: COLORS[0] });
			}
			const rest = {};
			for (const [k, x] of Object.entries(sc)) if (!Array.isArray(x)) rest[k] = x;
			if (Object.keys(rest).length) side.push(kvBlock("Scan", rest));
		} else {
			const U = res.uncontrolled || {}, C = res.controlled || {};
			const tOn = res.t_on;
			/* time history: beta_dot of both runs, the switch-on marked */
			const th = plotBox(main, { title: "Uncontrolled and controlled: beta_dot over time", xlabel: withUnit("tau"), ylabel: withUnit("beta_dot"),
				file: "control-history-" + doc.id.slice(0, 8), caption: cap });
			th.kind = "control-history";
			for (const [run, name, color] of [[U, "uncontrolled", "#8c959f"], [C, "controlled", COLORS[1]]])
				if (run.history && run.history.t) th.add({ name, kind: "line", x: run.history.t, y: columns(run.history.x, 2), color });
			if (typeof tOn === "number") {
				const ys = (C.history && C.history.x ? Array.from(columns(C.history.x, 2)) : []).concat(U.history && U.history.x ? Array.from(columns(U.history.x, 2)) : []);
				const lo = Math.min(...ys), hi = Math.max(...ys);
				if (isFinite(lo)) th.add({ name: "switch-on", kind: "line", x: [tOn, tOn], y: [lo, hi], color: "#bf8700", dash: [4, 3], width: 1 });
			}
			/* section points of both */
			const pp = plotBox(main, { title: "Section points (tau = nT) of the last periods", xlabel: withUnit("beta", "(wrapped)"),
				ylabel: withUnit("beta_dot"), file: "control-section-" + doc.id.slice(0, 8), caption: cap });
			pp.kind = "control-section";
			for (const [run, name, color, size] of [[U, "uncontrolled", "#8c959f", 4], [C, "controlled", COLORS[1], 6]])
				if (run.section && run.section.x) pp.add({ name, kind: "points", x: columns(run.section.x, 1).map(wrapAngle),
					y: columns(run.section.x, 2), color, size });
			/* the control signal */
			if (res.signal && res.signal.t) {
				const sp = plotBox(main, { title: "Control signal", xlabel: withUnit("tau"), ylabel: "u (units of m or of the channel)",
					file: "control-signal-" + doc.id.slice(0, 8), caption: cap });
				sp.add({ name: "u", kind: "line", x: res.signal.t, y: res.signal.u, color: COLORS[0] });
			}
			/* effort per period over time */
			const pe = res.effort && res.effort.per_period;
			if (pe && Array.isArray(pe.rms)) {
				const t0 = typeof tOn === "number" ? tOn : 0;
				const x = pe.rms.map((_, k) => t0 + (k + 1) * T);
				const ep = plotBox(main, { title: "Control effort per period after switch-on", xlabel: withUnit("tau"), ylabel: "effort",
					logY: true, logToggle: true, file: "control-effort-" + doc.id.slice(0, 8), caption: cap });
				ep.kind = "control-effort";
				ep.add({ name: "RMS per period", kind: "line", x, y: pe.rms, color: COLORS[0] });
				if (Array.isArray(pe.max)) ep.add({ name: "max per period", kind: "line", x, y: pe.max, color: COLORS[3], dash: [4, 3] });
			}
			/* a strategy's own series over time */
			const par = res.parameter;
			if (par && typeof par === "object") {
				/* mu at the run's samples (those of the signal) */
				const t = par.t || par.tau || (res.signal && res.signal.t), mu = par.mu || par.value || par.values;
				if (Array.isArray(t) && Array.isArray(mu)) {
					const mp = plotBox(main, { title: "The adapted parameter mu over time", xlabel: withUnit("tau"), ylabel: "mu",
						file: "control-parameter-" + doc.id.slice(0, 8), caption: cap });
					mp.add({ name: "mu", kind: "line", x: t, y: mu, color: COLORS[2] });
				}
				const rest = {};
				for (const [k, x] of Object.entries(par)) if (!Array.isArray(x)) rest[k] = x;
				side.push(kvBlock("Parameter", rest));
			}
			const sf = res.switching_fraction;
			const sfa = Array.isArray(sf) ? sf : sf && Array.isArray(sf.per_period) ? sf.per_period : null;
			if (sfa) {
				const fp = plotBox(main, { title: "Switching fraction per period (bang-bang)", xlabel: "period after switch-on", ylabel: "fraction on",
					file: "control-switching-" + doc.id.slice(0, 8), caption: cap });
				fp.add({ name: "switching fraction", kind: "line", x: sfa.map((_, k) => k + 1), y: sfa, color: COLORS[4] });
			}
			/* exponents before and after */
			/* the adapted parameter's value under the exponents' table */
			const tbl = el("table", { class: "small-table control-exponents" }, el("tr", {}, el("th", { text: "" }),
				el("th", { text: "largest exponent [1 / tau]" }), el("th", { text: "± error" })));
			for (const [run, name] of [[U, "uncontrolled"], [C, "controlled"]])
				tbl.append(el("tr", {}, el("td", { text: name }), el("td", { text: run.exponent === undefined || run.exponent === null ? "-" : fmt(run.exponent) }),
					el("td", { text: run.exponent_error === undefined || run.exponent_error === null ? "" : fmt(run.exponent_error) })));
			main.append(el("section", { class: "block" }, el("h3", { text: "Exponents" }), tbl));
			if (res.effort) {
				const e = {};
				for (const [k, x] of Object.entries(res.effort)) if (typeof x !== "object") e[k] = x;
				side.push(kvBlock("Effort", Object.assign(e, { settled: res.settled, settle_time: res.settle_time })));
			}
			if (res.target) {
				const t = {};
				for (const [k, x] of Object.entries(res.target)) if (k !== "multipliers" && k !== "section") t[k] = x;
				if (res.target.multipliers) t.multipliers = res.target.multipliers.map(complexText).join(", ");
				side.push(kvBlock("Target", t));
			}
		}
		const j = res.judgement;
		if (j) {
			const box = el("section", { class: "block judgement " + (j.controlled ? "ok" : "bad") },
				el("h3", { text: "Judgement" }),
				el("p", { class: "verdict", text: (j.controlled ? "controlled" : j.infeasible ? "infeasible" : "not controlled") }),
				el("p", { class: "note", text: j.reason || "" }));
			if (Array.isArray(j.checks)) {
				const tb = el("table", { class: "small-table" });
				for (const c of j.checks)
					tb.append(el("tr", {}, el("td", { text: c.passed ? "yes" : "no" }), el("td", { text: c.name }), el("td", { class: "note", text: c.detail || "" })));
				box.append(tb);
			}
			main.prepend(box);
		}
	}

	/* ---------------- overlays: several jobs in one plot ------------------------ */

	const OVERLAY_COLORS = ["#0b3d91", "#cf222e", "#1a7f37", "#8250df", "#bf8700", "#0a7ea4"];

	/*
	 * What one finished job adds to each plot of an overlay, in colour c under name:
	 * diagram (parameter against a section component: bifurcation points, continuation
	 * branches), exponent (the largest Lyapunov exponent with its error bars), phase
	 * (beta against beta_dot: a trajectory with its section points, an IHB orbit drawn
	 * as the paper's "o"), history (beta_dot over tau).
	 */
	function layersOf(doc, res, comp, c, name) {
		const L = { diagram: [], exponent: [], phase: [], history: [], param: null };
		const kind = res.kind || doc.kind;
		const expo = (v, y, e) => {
			L.exponent.push({ name, kind: "line", x: v, y, color: c });
			if (e) L.exponent.push({ name: "", kind: "errors", x: v, y, e, color: c, width: 0.8 });
			L.exponent.push({ name: "", kind: "points", x: v, y, color: c, size: 3, label: (i) => name + (e ? ", ± " + fmt(e[i]) : "") });
		};
		if (kind === "bifurcation") {
			const { X, Y } = diagramPoints(res, comp);
			L.param = res.parameter || "gamma";
			L.diagram.push({ name, kind: "points", x: X, y: Y, color: c, size: 1.8, label: () => name });
			if (res.lyapunov_max) expo(res.values, res.lyapunov_max, res.lyapunov_max_error);
		} else if (kind === "lyapunov" && Array.isArray(res.values)) {
			L.param = res.parameter || "gamma";
			expo(res.values, res.exponents.map((r) => r[0]), (res.error || []).map((r) => (r || [])[0]));
		} else if (kind === "ihb") {
			if (res.branch) {
				L.param = ((doc.spec || {}).continuation || {}).parameter || "gamma";
				for (const s of branchSeries(res, comp, c, name + ": ")) L.diagram.push(s);
			}
			const orbit = (res.orbit && res.orbit.x) || [];
			if (orbit.length > 2) {
				const X = columns(orbit, 1).map(wrapAngle), Y = columns(orbit, 2);
				for (let i = 1; i < X.length; i++) if (Math.abs(X[i] - X[i - 1]) > Math.PI) X[i - 1] = NaN;
				L.phase.push({ name: "", kind: "line", x: X, y: Y, color: c, width: 0.8, monotoneX: false });
				const step = Math.max(1, Math.floor(orbit.length / (48 * (res.q || 1)))), ox = [], oy = [];
				for (let i = 0; i < orbit.length; i += step) if (isFinite(X[i])) { ox.push(X[i]); oy.push(Y[i]); }
				L.phase.push({ name: name + " (o: orbit samples)", kind: "marks", shape: "circle", x: ox, y: oy, color: c, size: 3.5, text: null });
			}
			const S = res.section || [];
			L.phase.push({ name: "", kind: "points", x: columns(S, 1).map(wrapAngle), y: columns(S, 2), color: c, size: 7,
				label: () => name + ": section point" });
		} else if (kind === "control") {
			if (res.scan && Array.isArray(res.scan.values)) {
				L.param = ((doc.spec || {}).scan || {}).parameter || "value";
				expo(res.scan.values, res.scan.exponent || [], res.scan.exponent_error);
			} else {
				for (const [run, tag, w] of [[res.uncontrolled, " uncontrolled", 0.6], [res.controlled, " controlled", 1.2]]) {
					if (!run || !run.history) continue;
					L.history.push({ name: name + tag, kind: "line", x: run.history.t, y: columns(run.history.x, 2), color: c, width: w,
						dash: tag === " uncontrolled" ? [3, 3] : null });
					if (run.section && run.section.x)
						L.phase.push({ name: name + tag + " (section)", kind: "points", x: columns(run.section.x, 1).map(wrapAngle),
							y: columns(run.section.x, 2), color: c, size: tag === " controlled" ? 6 : 3 });
				}
			}
		} else if (kind === "simulate") {
			const x = res.x || [], t = res.t || [], P = res.poincare || [];
			const X = columns(x, 1).map(wrapAngle), Y = columns(x, 2);
			for (let i = 1; i < X.length; i++) if (Math.abs(X[i] - X[i - 1]) > Math.PI) X[i - 1] = NaN;
			if (samplesPerPeriod(doc, res) >= 60)
				L.phase.push({ name: name + " (trajectory)", kind: "line", x: X, y: Y, color: c, width: 0.8, monotoneX: false });
			L.phase.push({ name: name + " (section)", kind: "points", x: columns(P, 1).map(wrapAngle), y: columns(P, 2), color: c, size: 5 });
			L.history.push({ name, kind: "line", x: t, y: columns(x, 2), color: c });
		}
		return L;
	}

	/* The overlay of state.overlay's jobs in the result panel; jobs not finished yet are
	 * listed with their progress and drawn when they end. */
	let overlaySeq = 0;
	async function renderOverlay() {
		const ov = state.overlay;
		if (!ov) return;
		const seq = ++overlaySeq;
		state.open = null;
		const box = $("result");
		delete box.dataset.ready;
		box.dataset.id = "";
		const docs = await Promise.all(ov.ids.map((id) => api("GET", "/v1/jobs/" + id).then((r) => r.status === 200 ? r.doc : null)));
		const results = await Promise.all(docs.map((d) => d && d.status === "done" ?
			api("GET", "/v1/jobs/" + d.id + "/result").then((r) => r.status === 200 ? r.doc : null) : null));
		if (seq !== overlaySeq || state.overlay !== ov) return;
		const list = el("table", { class: "small-table overlay-jobs" });
		docs.forEach((d, k) => {
			const c = OVERLAY_COLORS[k % OVERLAY_COLORS.length], sw = el("i", { class: "swatch" });
			sw.style.background = c;
			const st = d ? el("span", { class: "st " + d.status, text: d.status }) : el("span", { text: "not found" });
			if (d && !FINAL.includes(d.status)) { st.append(progressBar(d)); watch(d.id); }
			list.append(el("tr", { "data-id": ov.ids[k] }, el("td", {}, sw), el("td", { text: ov.names[k] }),
				el("td", { class: "mono", text: ov.ids[k].slice(0, 10) }), el("td", {}, st),
				el("td", { class: "note", text: d ? keyParams(d.kind, d.spec) : "" })));
		});
		const close = el("button", { type: "button", class: "small", text: "Close the overlay" });
		close.addEventListener("click", () => { state.overlay = null; box.replaceChildren(el("p", { class: "note", text: "Open a job from the list." })); });
		const head = el("div", { class: "job-head" }, el("strong", { text: "Overlay of " + ov.ids.length + " jobs" }),
			el("span", { class: "job-tools" }, close));
		const ctl = el("div", { class: "plot-controls" }), plots = el("div", { class: "plots" });
		box.replaceChildren(head, list, ctl, plots);
		state.plots = [];
		let comp = ov.comp === undefined ? 1 : ov.comp;
		const draw = () => {
			plots.replaceChildren();
			state.plots = [];
			const L = { diagram: [], exponent: [], phase: [], history: [] };
			let pname = null;
			docs.forEach((d, k) => {
				if (!d || !results[k]) return;
				const l = layersOf(d, results[k], comp, OVERLAY_COLORS[k % OVERLAY_COLORS.length], ov.names[k]);
				for (const key of Object.keys(L)) L[key].push(...l[key]);
				pname = pname || l.param;
			});
			const caption = () => docs.filter((d) => d).map((d, k) => ov.names[k] + ": " + d.kind + " " + d.id.slice(0, 10) + ", " +
				keyParams(d.kind, d.spec)).concat(["units: tau = omega_n t (dimensionless); angles rad, rates rad / tau, exponents 1 / tau, gamma in g0"]);
			const P = (key, opts) => {
				if (!L[key].length) return;
				const p = plotBox(plots, Object.assign({ file: "overlay-" + key, caption }, opts));
				p.kind = "overlay-" + key;
				for (const s of L[key]) p.add(s);
			};
			const pn = pname || "gamma";
			P("diagram", { title: "Bifurcation diagram and branches (" + docs.length + " jobs)", xlabel: withUnit(pn),
				ylabel: withUnit(NAMES[comp], "on the section"), tall: true });
			P("exponent", { title: "Largest Lyapunov exponent (bars: +- error)", xlabel: withUnit(pn), ylabel: EXP_UNIT });
			P("phase", { title: "Phase portraits and section points", xlabel: withUnit("beta", "(wrapped)"), ylabel: withUnit("beta_dot"), tall: true });
			P("history", { title: "beta_dot over time", xlabel: withUnit("tau"), ylabel: withUnit("beta_dot") });
			for (const p of state.plots) p.draw();
		};
		ctl.append(selectBox("y", NAMES.map((n, k) => [String(k), n]), String(comp), (v) => { comp = ov.comp = Number(v); draw(); }));
		draw();
		const pending = docs.filter((d) => d && !FINAL.includes(d.status)).length;
		box.dataset.overlay = String(results.filter((r) => r).length);
		if (pending === 0) box.dataset.ready = "overlay";
	}

	function showOverlay(ids, names) {
		state.overlay = { ids, names };
		for (const tr of document.querySelectorAll("#jobs tr")) tr.classList.remove("selected");
		renderOverlay();
	}

	function viewOptions() {
		const s = $("view");
		s.replaceChildren(new Option("(none)", ""), ...VIEWS.map((v) => new Option(v.label, v.id)));
		s.addEventListener("change", () => {
			const v = VIEWS.find((x) => x.id === s.value);
			$("view-note").textContent = v ? (v.note ? v.note + " " : "") + v.jobs.length + " jobs (a job run before is a cache hit)." : "";
		});
		$("view-run").addEventListener("click", () => {
			const v = VIEWS.find((x) => x.id === s.value);
			if (v) runView(v);
		});
	}

	/* Submit every job of a view (cached ones answer at once) and overlay them. */
	async function runView(v) {
		$("view-run").disabled = true;
		try {
			const ids = [];
			for (const j of v.jobs) {
				const r = await api("POST", "/v1/jobs", j.spec);
				if (r.status !== 200 && r.status !== 202) {
					$("view-note").textContent = v.label + ": " + ((r.doc && r.doc.detail) || "HTTP " + r.status);
					return;
				}
				remember(r.doc);
				ids.push(r.doc.id);
			}
			showOverlay(ids, v.jobs.map((j) => j.name));
			refreshList();
		} finally {
			$("view-run").disabled = false;
		}
	}

	/* ---------------- settings, start-up ----------------------------------------- */

	/*
	 * The service's origin for a base URL ("" = this page's), or null when it is not a URL.
	 * A token is kept per service origin (localStorage "gimbal.token@<origin>") and sent
	 * only there; a page link cannot carry one (?token= is dropped unread), and a link's
	 * ?api= naming an origin this browser has not used before is confirmed first, so a
	 * crafted link cannot point the dashboard, and its saved token, at another listener.
	 */
	function originOf(api) {
		if (!api) return location.origin;
		try {
			const u = new URL(api, location.href);
			return u.protocol === "http:" || u.protocol === "https:" ? u.origin : null;
		} catch (e) {
			return null;
		}
	}

	function tokenKey(origin) { return "gimbal.token@" + origin; }

	function approvedOrigins() {
		try {
			const a = JSON.parse(localStorage.getItem("gimbal.origins") || "[]");
			return Array.isArray(a) ? a : [];
		} catch (e) {
			return [];
		}
	}

	function approveOrigin(origin) {
		const a = approvedOrigins();
		if (!a.includes(origin)) localStorage.setItem("gimbal.origins", JSON.stringify(a.concat([origin])));
	}

	function savedToken(api) {
		const o = originOf(api);
		return o ? localStorage.getItem(tokenKey(o)) || "" : "";
	}

	function readSettings() {
		const q = new URLSearchParams(location.search);
		let api = q.get("api");
		const fromLink = api !== null;
		/* the token of the former single slot belonged to the service then saved */
		const old = localStorage.getItem("gimbal.token");
		if (old !== null) {
			const o = originOf(localStorage.getItem("gimbal.api") || "");
			if (old && o && localStorage.getItem(tokenKey(o)) === null) localStorage.setItem(tokenKey(o), old);
			localStorage.removeItem("gimbal.token");
		}
		if (api === null) api = localStorage.getItem("gimbal.api") || "";
		api = api.trim().replace(/\/+$/, "");
		const origin = originOf(api);
		if (origin === null) {
			api = "";
		} else if (fromLink && origin !== location.origin && !approvedOrigins().includes(origin)) {
			if (window.confirm("This link asks the dashboard to use the gimbal service at " + origin +
				", not the one that served this page. Connect to it (and remember the choice)?")) {
				approveOrigin(origin);
			} else {
				api = "";
			}
		}
		if (q.has("token") || (fromLink && api === "")) {
			q.delete("token");
			if (api === "") q.delete("api");
			history.replaceState(null, "", location.pathname + (q.toString() ? "?" + q : ""));
		}
		state.api = api;
		state.token = savedToken(api);
		$("api-url").value = state.api;
		$("api-token").value = state.token;
	}

	async function applySettings(ev) {
		if (ev) ev.preventDefault();
		const api = $("api-url").value.trim().replace(/\/+$/, "");
		const origin = originOf(api);
		if (origin === null) {
			$("conn").textContent = "not a URL";
			$("conn").className = "conn bad";
			return;
		}
		let token = $("api-token").value;
		/* a token typed for one service is never carried over to another */
		if (origin !== originOf(state.api) && token === state.token) token = savedToken(api);
		if (origin !== location.origin) approveOrigin(origin);   /* typed here: the user's choice */
		state.api = api;
		state.token = token;
		localStorage.setItem("gimbal.api", state.api);
		if (token) localStorage.setItem(tokenKey(origin), token);
		else localStorage.removeItem(tokenKey(origin));
		$("api-token").value = token;
		const q = new URLSearchParams(location.search);
		if (state.api) q.set("api", state.api); else q.delete("api");
		q.delete("token");
		history.replaceState(null, "", location.pathname + (q.toString() ? "?" + q : ""));
		for (const c of state.streams.values()) c.abort();
		state.streams.clear();
		state.jobs.clear();
		state.extra = [];
		await start();
	}

	function presetOptions() {
		const s = $("preset");
		s.replaceChildren(new Option("(none: defaults)", ""), ...PRESETS.map((p) => new Option(p.label, p.id)));
		s.addEventListener("change", () => {
			const p = PRESETS.find((x) => x.id === s.value);
			clearErrors();
			$("preset-note").textContent = p && p.note ? p.note : "";
			if (p) loadSpec(p.spec);
			else fillForm({ kind: formKind });
		});
	}

	async function start() {
		await checkHealth();
		await loadSchema();
		renderForm($("kind").value);
		await refreshList();
		scheduleList();
		const q = new URLSearchParams(location.search);
		if (q.get("job")) openJob(q.get("job"));
	}

	function init() {
		readSettings();
		presetOptions();
		viewOptions();
		$("overlay").addEventListener("click", () => {
			const ids = [...state.ticked];
			showOverlay(ids, ids.map((id) => {
				const d = state.jobs.get(id) || {};
				return (d.kind || "job") + " " + id.slice(0, 6);
			}));
		});
		$("settings").addEventListener("submit", applySettings);
		$("kind").addEventListener("change", () => { renderForm($("kind").value); $("preset").value = ""; $("preset-note").textContent = ""; });
		$("job-form").addEventListener("submit", submit);
		$("job-form").addEventListener("input", (e) => { if (e.target.id !== "raw") syncRaw(); });
		$("job-form").addEventListener("change", (e) => { if (e.target.id !== "raw" && e.target.id !== "raw-use") syncRaw(); });
		$("f-status").addEventListener("change", () => { state.extra = []; refreshList(); });
		$("f-kind").addEventListener("change", () => { state.extra = []; refreshList(); });
		$("more").addEventListener("click", moreJobs);
		window.gimbalDashboard = { state, openJob, refreshList, loadSpec, formSpec, showOverlay, keyParams };
		start();
	}

	init();
})();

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
	const { PRESETS } = window.GbForms;
	const { build: buildForms } = window.GbFormSchema;
	/* kind -> form (forms.js), from the service's /v1/openapi.json */
	let FORMS = {};
	let formsError = null;     /* why there are no forms: the document could not be read */
	const $ = (id) => document.getElementById(id);
	const FINAL = ["done", "failed", "cancelled"];
	const COLORS = ["#1f6feb", "#cf222e", "#1a7f37", "#8250df", "#bf8700"];
	const LIST_POLL_MS = 2000;
	const MAX_STREAMS = 3;       /* event streams held at once (browsers allow 6 per host) */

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
			let v;
			if (f.type === "state") {
				const xs = [0, 1, 2].map((i) => $(inputId(f.p, i)).value.trim());
				if (xs.every((x) => x === "")) continue;
				v = xs.map((x) => numeric(x) === undefined ? null : numeric(x));
			} else if (f.type === "bool") {
				v = $(inputId(f.p)).checked;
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

	function jobRow(doc) {
		const tr = el("tr", { "data-id": doc.id, class: doc.id === state.open ? "selected" : "" });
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
		tr.append(el("td", { text: doc.kind }), el("td", { class: "mono", text: doc.id.slice(0, 12), title: doc.id }),
			st, el("td", { text: when(doc.created_at) }), actions);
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
				$("jobs").replaceChildren(el("tr", {}, el("td", { colspan: 5, class: "form-error",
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
			job.progress = doc.progress;
			if (job.status === "queued") job.status = "running";
		} else {
			Object.assign(job, doc);
		}
		state.jobs.set(id, job);
		updateProgress(id, job);
		if (name === "end") {
			refreshList();
			if (state.open === id) openJob(id);
		}
	}

	function updateProgress(id, job) {
		for (const bar of document.querySelectorAll('[data-id="' + id + '"] .bar, #result[data-id="' + id + '"] .bar')) {
			const p = Math.max(0, Math.min(1, Number(job.progress) || 0));
			bar.firstChild.style.width = (p * 100).toFixed(1) + "%";
			bar.setAttribute("aria-valuenow", Math.round(p * 100));
		}
		const s = document.querySelector('#result[data-id="' + id + '"] .job-status');
		if (s) s.textContent = job.status + (job.status === "running" ? " " + (100 * (job.progress || 0)).toFixed(0) + "%" : "");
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
		for (const tr of document.querySelectorAll("#jobs tr"))
			tr.classList.toggle("selected", tr.dataset.id === id);
		const r = await api("GET", "/v1/jobs/" + id);
		if (seq !== openSeq) return;
		const box = $("result");
		box.dataset.id = id;
		delete box.dataset.ready;
		if (r.status !== 200) {
			box.replaceChildren(el("p", { class: "form-error", text: (r.doc && r.doc.detail) || "HTTP " + r.status }));
			return;
		}
		const doc = r.doc;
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

	/* ---------------- results ----------------------------------------------------- */

	/* A block of key: value rows of obj (nested objects indented). */
	function kvBlock(title, obj) {
		const dl = el("dl", { class: "kv" });
		const add = (o, depth) => {
			for (const [k, v] of Object.entries(o || {})) {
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
		else main.append(el("pre", { class: "raw", text: JSON.stringify(res, null, 1).slice(0, 20000) }));
		const dl = el("button", { type: "button", class: "small", text: "Download result JSON" });
		dl.addEventListener("click", () => download(new Blob([JSON.stringify(res)], { type: "application/json" }),
			kind + "-" + doc.id.slice(0, 12) + ".json"));
		box.append(el("div", { class: "result-grid" }, main, sideBlocks(res, side)), el("p", {}, dl));
		for (const p of state.plots) p.draw();
		$("result").dataset.ready = kind;
	}

	function renderSimulate(main, side, doc, res) {
		const t = res.t || [], x = res.x || [], P = res.poincare || [];
		const thHolder = el("div", {}), ctl = el("div", { class: "plot-controls" }), holder = el("div", {});
		main.append(ctl, thHolder, holder);
		let cx = 1, cy = 2, wrap = true;
		const history = () => {
			thHolder.replaceChildren();
			state.plots = state.plots.filter((p) => p.kind !== "history");
			const th = plotBox(thHolder, { title: "Time history", xlabel: "tau", ylabel: "state",
				file: "time-history-" + doc.id.slice(0, 8) });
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
		const phase = () => {
			holder.replaceChildren();
			state.plots = state.plots.filter((p) => p.kind !== "phase");
			const pp = plotBox(holder, { title: "Phase portrait and Poincaré section", xlabel: NAMES[cx] + (cx === 1 && wrap ? " (wrapped)" : ""),
				ylabel: NAMES[cy] + (cy === 1 && wrap ? " (wrapped)" : ""), tall: true, file: "phase-" + doc.id.slice(0, 8) });
			pp.kind = "phase";
			const f = (k) => (rows) => {
				const c = columns(rows, k);
				if (k === 1 && wrap) {
					/* break the line where beta wraps */
					for (let i = 0; i < c.length; i++) c[i] = wrapAngle(c[i]);
				}
				return c;
			};
			const X = f(cx)(x), Y = f(cy)(x);
			if (wrap && (cx === 1 || cy === 1))
				for (let i = 1; i < X.length; i++)
					if (Math.abs(X[i] - X[i - 1]) > Math.PI || Math.abs(Y[i] - Y[i - 1]) > Math.PI) { X[i - 1] = NaN; }
			pp.add({ name: "trajectory", kind: "line", x: X, y: Y, color: "#8c959f", width: 0.8, monotoneX: false });
			const pt = res.poincare_t || [];
			pp.add({ name: "Poincaré (tau = nT)", kind: "points", x: f(cx)(P), y: f(cy)(P), color: "#cf222e", size: 5,
				label: (i) => pt[i] !== undefined ? "tau = " + fmt(pt[i]) : "" });
			pp.draw();
		};
		const opts = NAMES.map((n, k) => [String(k), n]);
		ctl.append(el("span", { class: "inline", text: "phase portrait:" }), selectBox("x", opts, String(cx), (v) => { cx = Number(v); phase(); }),
			selectBox("y", opts, String(cy), (v) => { cy = Number(v); phase(); }));
		const wcb = el("input", { type: "checkbox" });
		wcb.checked = wrap;
		wcb.addEventListener("change", () => { wrap = wcb.checked; history(); phase(); });
		ctl.append(el("label", { class: "inline" }, wcb, " wrap beta into (-pi, pi]"));
		history();
		phase();
		const sp = res.spectrum;
		if (sp && sp.f_eta && sp.psd) {
			const ps = plotBox(main, { title: "Power spectrum of " + (sp.component_name || "x" + (sp.component + 1)) + " (Welch)",
				xlabel: "frequency / (eta / 2 pi)", ylabel: "PSD", logY: true, file: "spectrum-" + doc.id.slice(0, 8) });
			ps.add({ name: "PSD", kind: "line", x: sp.f_eta, y: sp.psd, color: COLORS[0],
				label: (i) => "f = " + fmt(sp.f[i]) + " cycles/tau" });
			const s = {};
			for (const k of Object.keys(sp))
				if (!Array.isArray(sp[k]) || sp[k].length <= 8) s[k] = sp[k];
			side.push(kvBlock("Spectrum", s));
		}
		const info = { samples: t.length, poincare_points: P.length };
		side.push(kvBlock("Run", info));
		if (nonEmpty(res.invariants)) side.push(kvBlock("Invariants", res.invariants));
	}

	function renderBifurcation(main, side, doc, res) {
		const v = res.values || [], pts = res.points || [], per = res.period || [], wind = res.winding || [];
		let comp = 1;
		const ctl = el("div", { class: "plot-controls" });
		const holder = el("div", {});
		main.append(ctl, holder);
		const pname = res.parameter || "gamma";
		const draw = () => {
			holder.replaceChildren();
			state.plots = state.plots.filter((p) => p.kind !== "bif");
			let n = 0;
			for (const row of pts) n += row.length;
			const X = new Float64Array(n), Y = new Float64Array(n), I = new Int32Array(n);
			let k = 0;
			pts.forEach((row, i) => {
				for (const s of row) { X[k] = v[i]; Y[k] = s[comp]; I[k] = i; k++; }
			});
			const p = plotBox(holder, { title: "Bifurcation diagram (" + n + " section points)", xlabel: pname,
				ylabel: NAMES[comp], tall: true, file: "bifurcation-" + doc.id.slice(0, 8),
				csv: () => {
					const rows = [pname + ",point," + NAMES.join(",") + ",period,winding"];
					pts.forEach((row, i) => row.forEach((s, j) => rows.push([v[i], j, s[0], s[1], s[2], per[i], wind[i]].join(","))));
					return rows.join("\n") + "\n";
				} });
			p.kind = "bif";
			p.add({ name: "", kind: "points", x: X, y: Y, color: "#0b3d91", size: 1.8,
				label: (j) => "period " + (per[I[j]] || "none") + ", winding " + fmt(wind[I[j]] || 0) +
					(per[I[j]] && res.winding_denominator ? " (" + res.winding_numerator[I[j]] + "/" +
						res.winding_denominator[I[j]] + ")" : "") });
			p.draw();
		};
		ctl.append(selectBox("y", NAMES.map((n, k) => [String(k), n]), "1", (s) => { comp = Number(s); draw(); }));
		draw();
		if (res.lyapunov_max) {
			const lp = plotBox(main, { title: "Largest Lyapunov exponent", xlabel: pname, ylabel: "lambda_1",
				file: "lyapunov-max-" + doc.id.slice(0, 8) });
			lp.add({ name: "zero", kind: "line", x: [v[0], v[v.length - 1]], y: [0, 0], color: "#8c959f", width: 0.8 });
			lp.add({ name: "lambda_1", kind: "line", x: v, y: res.lyapunov_max, color: COLORS[1] });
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
			const p = plotBox(main, { title: "Lyapunov exponents", xlabel: pname, ylabel: "lambda", tall: true,
				file: "lyapunov-" + doc.id.slice(0, 8),
				csv: () => {
					const rows = [pname + ",lambda1,lambda2,lambda3,err1,err2,err3,winding"];
					v.forEach((g, i) => rows.push([g, ...ex[i], ...(er[i] || []), (res.winding || [])[i]].join(",")));
					return rows.join("\n") + "\n";
				} });
			p.add({ name: "zero", kind: "line", x: [v[0], v[v.length - 1]], y: [0, 0], color: "#8c959f", width: 0.8 });
			for (let k = 0; k < 3; k++) {
				const y = ex.map((r) => r[k]);
				p.add({ name: "lambda_" + (k + 1), kind: "line", x: v, y, color: COLORS[k] });
				p.add({ name: "", kind: "points", x: v, y, color: COLORS[k], size: 3,
					label: (i) => "± " + fmt((er[i] || [])[k]) + ", winding " + fmt((res.winding || [])[i] || 0) });
			}
		} else {
			const tbl = el("table", { class: "small-table" }, el("tr", {}, el("th", { text: "" }), el("th", { text: "exponent" }),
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

	/* A periodic solution: its orbit over q T with the section points, its harmonics. */
	function renderIhb(main, side, doc, res) {
		const orbit = (res.orbit && res.orbit.x) || [], S = res.section || [];
		const n = orbit.length, tauEnd = (res.orbit && res.orbit.tau_end) || 0;
		const tau = Float64Array.from({ length: n }, (_, i) => n > 1 ? tauEnd * i / (n - 1) : 0);
		const th = plotBox(main, { title: "Periodic solution over " + (res.q || 1) + " T", xlabel: "tau", ylabel: "state",
			file: "ihb-orbit-" + doc.id.slice(0, 8) });
		NAMES.forEach((nm, k) => {
			const y = columns(orbit, k);
			if (k === 1) for (let i = 0; i < n; i++) y[i] = wrapAngle(y[i]);
			if (k === 1) for (let i = 1; i < n; i++) if (Math.abs(y[i] - y[i - 1]) > Math.PI) y[i - 1] = NaN;
			th.add({ name: nm + (k === 1 ? " (wrapped)" : ""), kind: "line", x: tau, y, color: COLORS[k] });
		});
		const pp = plotBox(main, { title: "Phase portrait and its section points", xlabel: "beta (wrapped)", ylabel: "beta_dot",
			tall: true, file: "ihb-phase-" + doc.id.slice(0, 8) });
		const X = columns(orbit, 1).map(wrapAngle), Y = columns(orbit, 2);
		for (let i = 1; i < X.length; i++) if (Math.abs(X[i] - X[i - 1]) > Math.PI) X[i - 1] = NaN;
		pp.add({ name: res.method || "ihb", kind: "line", x: X, y: Y, color: "#8c959f", monotoneX: false });
		pp.add({ name: "section (tau = nT)", kind: "points", x: columns(S, 1).map(wrapAngle), y: columns(S, 2), color: "#cf222e", size: 6 });
		const c = res.coefficients;
		if (c && Array.isArray(c.x2) && c.x2.length > 2) {
			const amp = (a) => { const out = []; for (let k = 1; 2 * k < a.length; k++) out.push(Math.hypot(a[2 * k - 1], a[2 * k])); return out; };
			const hp = plotBox(main, { title: "Harmonic amplitudes (of eta / q)", xlabel: "harmonic k", ylabel: "amplitude", logY: true,
				file: "ihb-harmonics-" + doc.id.slice(0, 8) });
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
					xlabel: "gamma", ylabel: "max |mu|", logY: true, file: "stability-chart-" + doc.id.slice(0, 8) });
				p.add({ name: "|mu| = 1", kind: "line", x: [ch.gamma[0], ch.gamma[ch.gamma.length - 1]], y: [1, 1], color: "#8c959f", width: 0.8 });
				names.forEach((n, k) => p.add({ name: n, kind: "line", x: ch.gamma, y: ch.modulus_max[n].map((r) => r[0]), color: COLORS[k] }));
			} else {
				names.forEach((n) => {
					const p = plotBox(main, { title: "Forced verdict, " + n + " (red unstable, green stable, grey marginal)",
						xlabel: "gamma", ylabel: "eta", file: "stability-" + n + "-" + doc.id.slice(0, 8) });
					for (const [val, color] of [[1, "#cf222e"], [-1, "#1a7f37"], [0, "#8c959f"]]) {
						const X = [], Y = [];
						ch.verdict[n].forEach((row, i) => row.forEach((vv, j) => { if (vv === val) { X.push(ch.gamma[i]); Y.push(ch.eta[j]); } }));
						p.add({ name: "", kind: "points", x: X, y: Y, color, size: 6 });
					}
				});
			}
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
		$("settings").addEventListener("submit", applySettings);
		$("kind").addEventListener("change", () => { renderForm($("kind").value); $("preset").value = ""; $("preset-note").textContent = ""; });
		$("job-form").addEventListener("submit", submit);
		$("job-form").addEventListener("input", (e) => { if (e.target.id !== "raw") syncRaw(); });
		$("job-form").addEventListener("change", (e) => { if (e.target.id !== "raw" && e.target.id !== "raw-use") syncRaw(); });
		$("f-status").addEventListener("change", () => { state.extra = []; refreshList(); });
		$("f-kind").addEventListener("change", () => { state.extra = []; refreshList(); });
		$("more").addEventListener("click", moreJobs);
		window.gimbalDashboard = { state, openJob, refreshList, loadSpec, formSpec };
		start();
	}

	init();
})();

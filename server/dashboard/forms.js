/*
 * forms.js: the form of each job kind, built from the service's OpenAPI document
 * (/v1/openapi.json, components.schemas.<Kind>Spec), so that the page's forms are the
 * service's spec and cannot drift from it.
 *
 * Widgets come from the schema of each property (its $ref and allOf resolved):
 *   number                     number field (text input, decimal keyboard)
 *   integer                    integer field (text input, numeric keyboard)
 *   boolean                    checkbox, initially `default`
 *   enum (string or integer)   select; a blank first option means "the default"
 *   other string               text field
 *   array of 3 numbers (State) three number fields
 *   object with properties     a fieldset of its own; its fields' pointers are nested
 *                              ("/output/spectrum/segments"); inside another object's
 *                              fieldset it is a nested fieldset
 *   oneOf / anyOf of objects   one fieldset with the union of their properties, in
 *                              first-seen order, and the union of their enums
 *   oneOf with a number        that number's field (a time: tau, or {"periods": n})
 *   other arrays, "kind"       not form fields
 * Properties keep the order of the schema's `properties`. A field's placeholder is
 * x-gimbal-form.placeholder, else String(default) when the schema has one (a number
 * below 1e-3 in exponent form: "1e-6"). Blank fields are left out of the spec, so the
 * service fills its default.
 *
 * Hints: an OpenAPI extension on a property schema (or on the schema a property $refs;
 * the property's own members win):
 *   "x-gimbal-form": {
 *     "label": str        the field's label or the fieldset's legend (default: the
 *                         property name)
 *     "group": str        the fieldset legend of a scalar property laid out at the top
 *                         level; properties with the same group share a fieldset, and
 *                         fieldsets come in order of first appearance (default group:
 *                         "Parameters")
 *     "toggle": true      on an object property: its fieldset has a switch, and its
 *                         fields are sent only when it is on (when on, the object is
 *                         sent even with no field filled)
 *     "inline": true      on an object property: no fieldset of its own; its
 *                         properties are laid out where the object would be (at the top
 *                         level they take their `group`), their pointers still nested
 *     "more": true        shown under a "more" disclosure at the end of its fieldset
 *     "hint": str         short help after the field
 *     "placeholder": str  what a blank field means when `default` is not a constant
 *                         ("20 T", "automatic", "from the guess"); "" for none; for a
 *                         State, the three placeholders separated by commas ("1, 3, 0")
 *     "hidden": true      not in the form
 *   }
 *
 * The result, per kind: { groups: [node], fields: [field], toggles: [pointer] } where a
 * node is { legend, p (object pointer, or null for a group), toggle, more, items:
 * [field | node] } and a field is { p, name, label, type: "num" | "int" | "bool" | "sel" |
 * "state" | "text", opts, int, def, ph, hint, more }. `fields` and `toggles` list every
 * field and switch of the tree, in order.
 */
(function (global) {
	"use strict";

	const DEFAULT_GROUP = "Parameters";
	const HINT = "x-gimbal-form";

	function own(o, k) {
		return o !== null && typeof o === "object" && Object.prototype.hasOwnProperty.call(o, k);
	}

	/* components.schemas.X of "#/components/schemas/X" (any local pointer, in fact). */
	function lookup(doc, ref) {
		if (typeof ref !== "string" || !ref.startsWith("#/")) return null;
		let o = doc;
		for (const raw of ref.slice(2).split("/")) {
			const k = raw.replace(/~1/g, "/").replace(/~0/g, "~");
			if (!own(o, k)) return null;
			o = o[k];
		}
		return o;
	}

	/* A schema with its $ref and allOf resolved into one object, and the hints gathered
	 * on the way (the outer schema's hints over the inner's). */
	function resolve(doc, s, depth) {
		if (s === null || typeof s !== "object" || (depth || 0) > 32) return { schema: {}, hints: {} };
		let schema = {}, hints = {};
		const merge = (r) => {
			const props = Object.assign({}, schema.properties || {}, r.schema.properties || {});
			Object.assign(schema, r.schema);
			if (schema.properties || r.schema.properties) schema.properties = props;
			Object.assign(hints, r.hints);
		};
		if (own(s, "$ref")) merge(resolve(doc, lookup(doc, s.$ref), (depth || 0) + 1));
		if (Array.isArray(s.allOf))
			for (const sub of s.allOf) merge(resolve(doc, sub, (depth || 0) + 1));
		for (const [k, v] of Object.entries(s))
			if (k !== "$ref" && k !== "allOf" && k !== HINT) schema[k] = v;
		if (own(s, HINT) && s[HINT] && typeof s[HINT] === "object") Object.assign(hints, s[HINT]);
		return { schema, hints };
	}

	/* The union of a oneOf's object schemas: their properties in first-seen order, the
	 * enums of a property named in several of them joined. */
	function union(doc, alts) {
		const props = {}, hints = {}, owners = {};
		let typed = true;
		for (const alt of alts) {
			const r = resolve(doc, alt);
			if (!r.schema.properties) continue;
			/* the member's `type` values, so that a field is sent only with them */
			const t = own(r.schema.properties, "type") ? resolve(doc, r.schema.properties.type).schema : null;
			const tv = t === null ? null : Array.isArray(t.enum) ? t.enum : own(t, "const") ? [t.const] : null;
			if (tv === null) typed = false;
			for (const [k, v] of Object.entries(r.hints)) if (!own(hints, k)) hints[k] = v;
			for (const k of Object.keys(r.schema.properties))
				if (tv !== null) owners[k] = (owners[k] || []).concat(tv.map(String));
			for (const [k, v] of Object.entries(r.schema.properties)) {
				if (!own(props, k)) {
					props[k] = v;
					continue;
				}
				const a = resolve(doc, props[k]), b = resolve(doc, v);
				if (Array.isArray(a.schema.enum) && Array.isArray(b.schema.enum)) {
					const e = a.schema.enum.slice();
					for (const x of b.schema.enum) if (!e.includes(x)) e.push(x);
					props[k] = Object.assign({}, a.schema, { enum: e },
						Object.keys(a.hints).length || Object.keys(b.hints).length ? { [HINT]: Object.assign({}, b.hints, a.hints) } : {});
				}
			}
		}
		return { type: "object", properties: props, [HINT]: hints, owners: typed ? owners : null };
	}

	function isState(s) {
		const it = s.items && typeof s.items === "object" ? s.items : null;
		return s.type === "array" && s.minItems === 3 && s.maxItems === 3 && it !== null &&
			(it.type === "number" || it.type === "integer");
	}

	/* A default as a placeholder: String(x), but small numbers as 1e-6 rather than
	 * 0.000001. */
	function text(x) {
		if (typeof x === "number" && x !== 0 && Math.abs(x) < 1e-3) return x.toExponential();
		return String(x);
	}

	function escapeKey(k) {
		return k.replace(/~/g, "~0").replace(/\//g, "~1");
	}

	/* The field of a scalar (or State) property, or null when it has no widget. */
	function field(p, name, s, h) {
		const f = { p, name, label: typeof h.label === "string" ? h.label : name };
		if (typeof h.hint === "string") f.hint = h.hint;
		if (h.more) f.more = true;
		const ph = own(h, "placeholder") ? h.placeholder : undefined;
		if (isState(s)) {
			f.type = "state";
			if (typeof ph === "string") {
				const parts = ph.split(/\s*,\s*/);
				f.ph = parts.length === 3 ? parts : [ph, "", ""];
			} else if (Array.isArray(ph)) {
				f.ph = ph.map(String);
			} else if (Array.isArray(s.default)) {
				f.ph = s.default.map(text);
			}
			return f;
		}
		if (s.type === "array" || s.type === "object") return null;
		if (Array.isArray(s.enum)) {
			f.type = "sel";
			f.opts = [""].concat(s.enum.map(String));
			f.int = s.type === "integer" || s.type === "number" || s.enum.every((x) => typeof x === "number");
			if (s.type === "boolean") return null;
			/* the blank option reads "(default)", or "(placeholder)" when there is one */
			if (typeof ph === "string" && ph !== "") f.ph = ph;
			return f;
		} else if (s.type === "boolean") {
			f.type = "bool";
			f.def = s.default === true;
			return f;
		} else if (s.type === "number") {
			f.type = "num";
		} else if (s.type === "integer") {
			f.type = "int";
		} else if (s.type === "string") {
			f.type = "text";
		} else {
			return null;
		}
		if (typeof ph === "string") f.ph = ph;
		else if (s.default !== undefined && s.default !== null && typeof s.default !== "object") f.ph = text(s.default);
		return f;
	}

	/* The form of one spec schema. */
	function buildForm(doc, spec) {
		const form = { groups: [], fields: [], toggles: [] };
		const groups = new Map();
		const topGroup = (legend) => {
			if (!groups.has(legend)) {
				const g = { legend, p: null, toggle: false, items: [] };
				groups.set(legend, g);
				form.groups.push(g);
			}
			return groups.get(legend);
		};
		const count = (node) => node.items.reduce((n, x) => n + (x.items ? count(x) : 1), 0);
		/* Lay out the properties of an object at pointer base into container (null: the
		 * top level). */
		const place = (props, base, container) => {
			for (const [name, raw] of Object.entries(props || {})) {
				if (base === "" && name === "kind") continue;
				const p = base + "/" + escapeKey(name);
				let { schema: s, hints: h } = resolve(doc, raw);
				if (h.hidden) continue;
				const alts = Array.isArray(s.oneOf) ? s.oneOf : s.anyOf;
				/* a time: a number (tau) or {"periods": n}; the field is the number (whose
				 * "300 T" the form turns into tau) */
				const num = Array.isArray(alts) && !s.properties ?
					alts.map((a) => resolve(doc, a).schema).find((a) => a.type === "number") : undefined;
				if (num) {
					s = Object.assign({}, num, s.description ? { description: s.description } : {});
				}
				let owners = null;
				if (!num && Array.isArray(alts) && !s.properties) {
					const u = union(doc, alts);
					if (Object.keys(u.properties).length > 0) {
						h = Object.assign({}, u[HINT], h);
						s = Object.assign({}, s, { type: "object", properties: u.properties });
						owners = u.owners;
					}
				}
				if (s.properties && typeof s.properties === "object" && (s.type === "object" || s.type === undefined)) {
					if (h.inline) {
						place(s.properties, p, container);
						continue;
					}
					const node = { legend: typeof h.label === "string" ? h.label : name, p, toggle: !!h.toggle,
						more: !!h.more, items: [] };
					if (typeof h.hint === "string") node.hint = h.hint;
					const nFields = form.fields.length, nToggles = form.toggles.length;
					if (node.toggle) form.toggles.push(p);
					place(s.properties, p, node);
					/* a union's own fields: sent only while its `type` is one of the
					 * members that have them (a box left ticked by a preset of another
					 * member is not sent to this one) */
					if (owners !== null)
						for (let i = nFields; i < form.fields.length; i++) {
							const f = form.fields[i], name = f.p.slice(p.length + 1);
							if (name !== "type" && !name.includes("/") && own(owners, name))
								f.only = { sel: p + "/type", values: owners[name] };
						}
					if (count(node) === 0) {           /* nothing the form can hold */
						form.fields.length = nFields;
						form.toggles.length = nToggles;
						continue;
					}
					if (container === null) form.groups.push(node);
					else container.items.push(node);
					continue;
				}
				const f = field(p, name, s, h);
				if (f === null) continue;
				if (container === null) topGroup(typeof h.group === "string" && h.group ? h.group : DEFAULT_GROUP).items.push(f);
				else container.items.push(f);
				form.fields.push(f);
			}
		};
		const r = resolve(doc, spec);
		place(r.schema.properties, "", null);
		return form;
	}

	/* The forms of every kind the document describes: each components.schemas.<X>Spec
	 * whose `kind` property is a one-value enum. */
	function build(doc) {
		const schemas = doc && doc.components && doc.components.schemas;
		if (!schemas || typeof schemas !== "object") throw new Error("no components.schemas");
		const forms = {};
		for (const [name, s] of Object.entries(schemas)) {
			if (!/Spec$/.test(name)) continue;
			const r = resolve(doc, s);
			const k = r.schema.properties && resolve(doc, r.schema.properties.kind).schema;
			if (!k || !Array.isArray(k.enum) || k.enum.length !== 1 || typeof k.enum[0] !== "string") continue;
			forms[k.enum[0]] = buildForm(doc, s);
		}
		return forms;
	}

	global.GbFormSchema = { build, buildForm, resolve };
})(window);

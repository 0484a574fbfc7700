/*
 * basin_bytes.inc: a settle task's output as bytes (basin.h, gb_basin_settle_task_save
 * and _load), included at the end of basin.c, whose private structs it reads.
 *
 * What a settle task writes, and so all that its bytes hold: the labels of its cells (the
 * round's list from k * task cells), and its task_out (the pending cells that found an
 * attractor not in the list, in cell order, the periods and steps it integrated, and
 * the tally of how its cells were decided, which the reduce adds to the stats and
 * whose by_image decides whether another image round follows: bytes without it (GBS1)
 * gave a loaded task none, so a process that loaded a round's tasks could run fewer
 * rounds than one that ran them, with other counts, and ranks could differ).
 * Nothing else of the basin changes in a task (basin.h: tasks read only what is fixed for
 * the round), so a process that loads every task's bytes of a round into its own copy of
 * the basin (in the same state: the same spec, the same images, the same earlier rounds)
 * and runs the reduce holds the state of one that ran them all, bit for bit.
 *
 * Layout (native byte order and sizes: the bytes go between ranks of one binary, or back
 * into the store of the machine that wrote them):
 *   u32 magic "GBS2", u32 sizeof(pend); u64 k, c0, c1, npend; i64 periods; u64 steps;
 *   i64 tally (by_attractor, by_basin, by_image, by_period, hist[GB_BASIN_PHIST]);
 *   (c1 - c0) int16 labels; npend raw pend structs.
 * A pend, tally or task_out that gains a field must be written here too: the static
 * asserts below stop a build whose pend or tally changed size until this file is looked
 * at.
 */

#define BYTES_MAGIC 0x32534247u       /* "GBS2" little-endian */
#define BYTES_TALLY (4 + GB_BASIN_PHIST)  /* int64s of the tally */

_Static_assert(sizeof(pend) == 8 + 4 + 4 + 8 + 4 + 4 + 8 * 3 * GB_BASIN_HIST,
	       "pend changed: write its new fields in basin_bytes.inc");
_Static_assert(sizeof(tally) == sizeof(long) * BYTES_TALLY,
	       "tally changed: write its new fields in basin_bytes.inc");

typedef struct bytes_head {
	uint32_t magic, pend_size;
	uint64_t k, c0, c1, npend;
	int64_t periods;
	uint64_t steps;
	int64_t tally[BYTES_TALLY];     /* by_attractor, by_basin, by_image, by_period, hist */
} bytes_head;

/* The tally to and from its int64s. */
static void bytes_tally_put(const tally *t, int64_t *v)
{
	int i;

	v[0] = t->by_attractor;
	v[1] = t->by_basin;
	v[2] = t->by_image;
	v[3] = t->by_period;
	for (i = 0; i < GB_BASIN_PHIST; i++)
		v[4 + i] = t->hist[i];
}

static int bytes_tally_get(const int64_t *v, tally *t)
{
	int i;

	for (i = 0; i < BYTES_TALLY; i++)
		if (v[i] < 0 || (int64_t)(long)v[i] != v[i])
			return -1;
	t->by_attractor = (long)v[0];
	t->by_basin = (long)v[1];
	t->by_image = (long)v[2];
	t->by_period = (long)v[3];
	for (i = 0; i < GB_BASIN_PHIST; i++)
		t->hist[i] = (long)v[4 + i];
	return 0;
}

/* The round's cells of task k: [*c0, *c1) of b->list. */
static void bytes_range(const gb_basin *b, size_t k, size_t *c0, size_t *c1)
{
	*c0 = k * SETTLE_TASK_CELLS;
	*c1 = *c0 + SETTLE_TASK_CELLS;
	if (*c1 > b->nlist)
		*c1 = b->nlist;
}

gb_status gb_basin_settle_task_save(const gb_basin *b, size_t k, unsigned char **bytes,
				    size_t *len, gb_error *err)
{
	const task_out *o;
	bytes_head h;
	size_t c0, c1, i, n;
	unsigned char *s;
	int16_t *lab;

	*bytes = NULL;
	*len = 0;
	if (!b->mapped || k >= gb_basin_settle_tasks(b) || b->out == NULL || k >= b->nout)
		return gb_error_set(err, GB_EINVAL, "task", "no such settle task");
	o = &b->out[k];
	bytes_range(b, k, &c0, &c1);
	memset(&h, 0, sizeof h);
	h.magic = BYTES_MAGIC;
	h.pend_size = (uint32_t)sizeof(pend);
	h.k = k;
	h.c0 = c0;
	h.c1 = c1;
	h.npend = o->n;
	h.periods = o->periods;
	h.steps = o->steps;
	bytes_tally_put(&o->t, h.tally);
	n = sizeof h + (c1 - c0) * sizeof *lab + o->n * sizeof(pend);
	s = malloc(n);
	if (s == NULL)
		return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	memcpy(s, &h, sizeof h);
	lab = malloc((c1 - c0 ? c1 - c0 : 1) * sizeof *lab);
	if (lab == NULL) {
		free(s);
		return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	}
	for (i = c0; i < c1; i++)
		lab[i - c0] = b->label[b->list[i]];
	memcpy(s + sizeof h, lab, (c1 - c0) * sizeof *lab);
	if (o->n > 0)
		memcpy(s + sizeof h + (c1 - c0) * sizeof *lab, o->p, o->n * sizeof(pend));
	free(lab);
	*bytes = s;
	*len = n;
	return GB_OK;
}

/* Is l a label a settle task may give (an attractor known now, unknown, pending, or
 * deferred by an image round to the next round)? */
static int bytes_label_ok(const gb_basin *b, int16_t l)
{
	return l == GB_BASIN_UNKNOWN || l == LBL_PEND || l == LBL_DEFER ||
	       (l >= 0 && l < b->nattr);
}

gb_status gb_basin_settle_task_load(gb_basin *b, size_t k, const unsigned char *bytes,
				    size_t len, gb_error *err)
{
	task_out *o;
	bytes_head h;
	size_t c0, c1, i, j;
	pend *p = NULL;
	int16_t *lab;
	tally t;

	if (!b->mapped || k >= gb_basin_settle_tasks(b) || b->out == NULL || k >= b->nout)
		return gb_error_set(err, GB_EINVAL, "task", "no such settle task");
	bytes_range(b, k, &c0, &c1);
	if (len < sizeof h)
		goto bad;
	memcpy(&h, bytes, sizeof h);
	if (h.magic != BYTES_MAGIC || h.pend_size != sizeof(pend) || h.k != k || h.c0 != c0 ||
	    h.c1 != c1 || h.npend > c1 - c0 || h.periods < 0 ||
	    len != sizeof h + (c1 - c0) * sizeof *lab + h.npend * sizeof(pend) ||
	    bytes_tally_get(h.tally, &t) != 0)
		goto bad;
	lab = malloc((c1 - c0 ? c1 - c0 : 1) * sizeof *lab);
	if (lab == NULL)
		return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	memcpy(lab, bytes + sizeof h, (c1 - c0) * sizeof *lab);
	for (i = 0; i < c1 - c0; i++)
		if (!bytes_label_ok(b, lab[i]))
			break;
	if (i < c1 - c0) {
		free(lab);
		goto bad;
	}
	if (h.npend > 0) {
		p = malloc(h.npend * sizeof *p);
		if (p == NULL) {
			free(lab);
			return gb_error_set(err, GB_ENOMEM, "", "out of memory");
		}
		memcpy(p, bytes + sizeof h + (c1 - c0) * sizeof *lab, h.npend * sizeof *p);
		/* pending cells: cells of this task (the round's list is sorted) whose label
		 * is pending */
		for (j = 0; j < h.npend; j++) {
			size_t lo = c0, hi = c1;

			while (lo < hi) {
				size_t mid = lo + (hi - lo) / 2;

				if (b->list[mid] < p[j].cell)
					lo = mid + 1;
				else
					hi = mid;
			}
			if (lo == c1 || b->list[lo] != p[j].cell || lab[lo - c0] != LBL_PEND ||
			    p[j].nh < 0 || p[j].nh > GB_BASIN_HIST || p[j].period < 0 ||
			    p[j].period > 16)
				break;
		}
		if (j < h.npend) {
			free(lab);
			free(p);
			goto bad;
		}
	}
	for (i = c0; i < c1; i++)
		b->label[b->list[i]] = lab[i - c0];
	free(lab);
	o = &b->out[k];
	free(o->p);
	o->p = p;
	o->n = o->cap = (size_t)h.npend;
	o->periods = (long)h.periods;
	o->steps = (unsigned long)h.steps;
	o->t = t;
	return GB_OK;
bad:
	return gb_error_set(err, GB_EINVAL, "task", "these bytes are not the output of settle "
			    "task %zu of this round (another round, spec or build, or corrupt)",
			    k);
}

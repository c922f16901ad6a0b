/* LM-cut's per-state computation, compiled: the same algorithm, step for step, as
 * LMCutHeuristic._evaluate in lmcut.py (which stays the reference and the fallback where this
 * module was not built). Same processing order, same supporter choice among ties, same
 * justification-graph bookkeeping, so both give the same value on every state; the tests check it.
 *
 * Kernel(num_facts, true_fact, goal_fact, pre, eff, owner, owner_cost)
 *   pre, eff: one list of fact indices per relaxed operator; owner: its cost owner (an index
 *   into owner_cost, the costs).
 * Kernel.evaluate(state: bytes, seconds: float = inf) -> float | None
 *   the LM-cut value of the state given as a little-endian fact bitset (inf: a dead end); the
 *   state may not hold TRUE or GOAL. None when the computation took more than `seconds`: the
 *   clock is read once per cut, so a large task stops within one cut of its time limit.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct {
    double value;
    int fact;
} Entry;

typedef struct {
    Entry *items;
    Py_ssize_t size, capacity;
} Heap;

typedef struct {
    int *items;
    Py_ssize_t size, capacity;
} IntList;

typedef struct {
    int *start; /* n + 1 offsets into items */
    int *items;
} Csr;

typedef struct {
    PyObject_HEAD
    int num_facts, num_ops, num_owners, words, true_fact, goal_fact;
    Csr pre, eff, precondition_of, achievers, copies;
    int *owner;
    double *op_cost;
    /* work space, reused by every evaluation */
    double *cost, *fact_cost, *op_value;
    int *supporter, *unsatisfied, *stack;
    unsigned *candidate_mark, *owner_mark, mark; /* marks of the current cut round */
    int started, ready;                           /* __init__ was called; it succeeded */
    IntList *supported; /* per fact: the reached operators whose supporter it is */
    IntList start;      /* the state's facts and TRUE */
    uint64_t *zone, *blocked;
    IntList costly, lowered;
    Heap heap;
} Kernel;

/* ---- small containers ---- */

/* room for one more item in a growing array (*items of *capacity, size used): 0, or -1 with
 * MemoryError set */
static int
reserve(void **items, Py_ssize_t *capacity, Py_ssize_t size, size_t item_size, Py_ssize_t first)
{
    if (size < *capacity)
        return 0;
    Py_ssize_t grown = *capacity ? 2 * *capacity : first;
    void *more = PyMem_Realloc(*items, grown * item_size);
    if (!more) {
        PyErr_NoMemory();
        return -1;
    }
    *items = more;
    *capacity = grown;
    return 0;
}

static int
list_append(IntList *list, int value)
{
    if (reserve((void **)&list->items, &list->capacity, list->size, sizeof(int), 8) < 0)
        return -1;
    list->items[list->size++] = value;
    return 0;
}

static inline int
entry_less(Entry a, Entry b)
{
    /* the order of Python's (value, fact) tuples */
    return a.value < b.value || (a.value == b.value && a.fact < b.fact);
}

static int
heap_push(Heap *heap, double value, int fact)
{
    if (reserve((void **)&heap->items, &heap->capacity, heap->size, sizeof(Entry), 64) < 0)
        return -1;
    Entry entry = {value, fact};
    Py_ssize_t i = heap->size++;
    while (i > 0) {
        Py_ssize_t parent = (i - 1) / 2;
        if (!entry_less(entry, heap->items[parent]))
            break;
        heap->items[i] = heap->items[parent];
        i = parent;
    }
    heap->items[i] = entry;
    return 0;
}

static Entry
heap_pop(Heap *heap)
{
    Entry top = heap->items[0];
    Entry last = heap->items[--heap->size];
    Py_ssize_t n = heap->size, i = 0;
    for (;;) {
        Py_ssize_t child = 2 * i + 1;
        if (child >= n)
            break;
        if (child + 1 < n && entry_less(heap->items[child + 1], heap->items[child]))
            child++;
        if (!entry_less(heap->items[child], last))
            break;
        heap->items[i] = heap->items[child];
        i = child;
    }
    if (n > 0)
        heap->items[i] = last;
    return top;
}

#define HAS(mask, bit) (((mask)[(bit) >> 6] >> ((bit) & 63)) & 1)
#define SET(mask, bit) ((mask)[(bit) >> 6] |= (uint64_t)1 << ((bit) & 63))

/* ---- construction ---- */

/* `lists` (one list of indices in 0..limit-1 per row, `expected` rows) as a Csr */
static int
csr_from_lists(PyObject *lists, Py_ssize_t expected, int limit, const char *name, Csr *out)
{
    PyObject *seq = PySequence_Fast(lists, name);
    if (!seq)
        return -1;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(seq), total = 0, capacity = 64;
    if (n != expected) {
        PyErr_Format(PyExc_ValueError, "%s: %zd lists, expected %zd", name, n, expected);
        Py_DECREF(seq);
        return -1;
    }
    out->start = PyMem_Calloc(n + 1, sizeof(int));
    out->items = PyMem_Malloc(capacity * sizeof(int));
    if (!out->start || !out->items) {
        Py_DECREF(seq);
        PyErr_NoMemory();
        return -1;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        /* each inner sequence is read once; its items must be ints, so that reading them runs no
         * Python code that could change the sequence under us */
        PyObject *inner = PySequence_Fast(PySequence_Fast_GET_ITEM(seq, i), name);
        if (!inner) {
            Py_DECREF(seq);
            return -1;
        }
        Py_ssize_t size = PySequence_Fast_GET_SIZE(inner);
        if (size > INT_MAX - total) {
            PyErr_Format(PyExc_OverflowError, "%s: too many entries", name);
            Py_DECREF(inner);
            Py_DECREF(seq);
            return -1;
        }
        if (total + size > capacity) {
            while (total + size > capacity)
                capacity *= 2;
            int *items = PyMem_Realloc(out->items, capacity * sizeof(int));
            if (!items) {
                Py_DECREF(inner);
                Py_DECREF(seq);
                PyErr_NoMemory();
                return -1;
            }
            out->items = items;
        }
        PyObject **values = PySequence_Fast_ITEMS(inner);
        for (Py_ssize_t j = 0; j < size; j++) {
            if (!PyLong_Check(values[j])) {
                PyErr_Format(PyExc_TypeError, "%s[%zd]: %R is not an int", name, i, values[j]);
                Py_DECREF(inner);
                Py_DECREF(seq);
                return -1;
            }
            long value = PyLong_AsLong(values[j]);
            if (value == -1 && PyErr_Occurred()) {
                Py_DECREF(inner);
                Py_DECREF(seq);
                return -1;
            }
            if (value < 0 || value >= limit) {
                PyErr_Format(PyExc_ValueError, "%s[%zd]: index %ld out of range 0..%d", name, i,
                             value, limit - 1);
                Py_DECREF(inner);
                Py_DECREF(seq);
                return -1;
            }
            out->items[total++] = (int)value;
        }
        out->start[i + 1] = (int)total;
        Py_DECREF(inner);
    }
    Py_DECREF(seq);
    return 0;
}

/* the transpose of `csr` (n rows over m columns): for each column, the rows holding it */
static int
csr_transpose(const Csr *csr, int n, int m, Csr *out)
{
    int total = csr->start[n];
    out->start = PyMem_Calloc(m + 1, sizeof(int));
    out->items = PyMem_Calloc(total ? total : 1, sizeof(int));
    int *fill = PyMem_Calloc(m ? m : 1, sizeof(int));
    if (!out->start || !out->items || !fill) {
        PyMem_Free(fill);
        PyErr_NoMemory();
        return -1;
    }
    for (int k = 0; k < total; k++)
        out->start[csr->items[k] + 1]++;
    for (int c = 0; c < m; c++)
        out->start[c + 1] += out->start[c];
    for (int row = 0; row < n; row++) /* rows in increasing order, as the Python index is built */
        for (int k = csr->start[row]; k < csr->start[row + 1]; k++) {
            int c = csr->items[k];
            out->items[out->start[c] + fill[c]++] = row;
        }
    PyMem_Free(fill);
    return 0;
}

static void
csr_free(Csr *csr)
{
    PyMem_Free(csr->start);
    PyMem_Free(csr->items);
}

static void
Kernel_dealloc(Kernel *self)
{
    csr_free(&self->pre);
    csr_free(&self->eff);
    csr_free(&self->precondition_of);
    csr_free(&self->achievers);
    csr_free(&self->copies);
    PyMem_Free(self->owner);
    PyMem_Free(self->op_cost);
    PyMem_Free(self->cost);
    PyMem_Free(self->fact_cost);
    PyMem_Free(self->op_value);
    PyMem_Free(self->supporter);
    PyMem_Free(self->unsatisfied);
    PyMem_Free(self->stack);
    PyMem_Free(self->candidate_mark);
    PyMem_Free(self->owner_mark);
    if (self->supported)
        for (int f = 0; f < self->num_facts; f++)
            PyMem_Free(self->supported[f].items);
    PyMem_Free(self->supported);
    PyMem_Free(self->start.items);
    PyMem_Free(self->zone);
    PyMem_Free(self->costly.items);
    PyMem_Free(self->lowered.items);
    PyMem_Free(self->heap.items);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int
Kernel_init(Kernel *self, PyObject *args, PyObject *kwargs)
{
    static char *keywords[] = {"num_facts", "true_fact", "goal_fact", "pre", "eff",
                               "owner", "owner_cost", NULL};
    int num_facts, true_fact, goal_fact;
    PyObject *pre, *eff, *owner, *owner_cost;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "iiiOOOO", keywords, &num_facts, &true_fact,
                                     &goal_fact, &pre, &eff, &owner, &owner_cost))
        return -1;
    if (self->started) { /* buffers of a first call, finished or failed, are never overwritten */
        PyErr_SetString(PyExc_RuntimeError, "a Kernel is initialised once");
        return -1;
    }
    self->started = 1;
    if (num_facts <= 0 || num_facts > INT_MAX - 64 || true_fact < 0 || true_fact >= num_facts ||
        goal_fact < 0 || goal_fact >= num_facts || true_fact == goal_fact) {
        PyErr_SetString(PyExc_ValueError, "Kernel: num_facts, true_fact or goal_fact out of range");
        return -1;
    }
    Py_ssize_t num_ops = PyObject_Length(pre), num_owners = PyObject_Length(owner_cost);
    if (num_ops < 0 || num_owners < 0)
        return -1;
    if (num_ops > INT_MAX - 1 || num_owners > INT_MAX - 1) {
        PyErr_SetString(PyExc_OverflowError, "Kernel: too many operators");
        return -1;
    }
    self->num_facts = num_facts;
    self->num_ops = (int)num_ops;
    self->num_owners = (int)num_owners;
    self->true_fact = true_fact;
    self->goal_fact = goal_fact;
    self->words = (num_facts + 63) / 64;
    if (csr_from_lists(pre, num_ops, num_facts, "pre", &self->pre) < 0 ||
        csr_from_lists(eff, num_ops, num_facts, "eff", &self->eff) < 0)
        return -1;
    int no = self->num_ops, nf = num_facts, w = self->words;
    for (int o = 0; o < no; o++)
        if (self->pre.start[o + 1] == self->pre.start[o]) {
            PyErr_Format(PyExc_ValueError, "pre[%d] is empty", o);
            return -1;
        }
    self->owner = PyMem_Calloc(no ? no : 1, sizeof(int));
    self->op_cost = PyMem_Calloc(no ? no : 1, sizeof(double));
    if (!self->owner || !self->op_cost) {
        PyErr_NoMemory();
        return -1;
    }
    /* costs are per owner, so the copies of one owner cannot disagree */
    PyObject *costs = PySequence_Fast(owner_cost, "owner_cost");
    if (!costs)
        return -1;
    if (PySequence_Fast_GET_SIZE(costs) != num_owners) {
        PyErr_SetString(PyExc_RuntimeError, "owner_cost changed size");
        Py_DECREF(costs);
        return -1;
    }
    double *by_owner_cost = PyMem_Calloc(num_owners ? num_owners : 1, sizeof(double));
    if (!by_owner_cost) {
        Py_DECREF(costs);
        PyErr_NoMemory();
        return -1;
    }
    for (Py_ssize_t c = 0; c < num_owners; c++) {
        /* floats and ints only: converting them runs no Python code that could change the list */
        PyObject *item = PySequence_Fast_GET_ITEM(costs, c);
        double value;
        if (PyFloat_Check(item))
            value = PyFloat_AS_DOUBLE(item);
        else if (PyLong_Check(item))
            value = PyLong_AsDouble(item);
        else {
            PyErr_Format(PyExc_TypeError, "owner_cost[%zd]: %R is not a number", c, item);
            break;
        }
        if (value == -1.0 && PyErr_Occurred())
            break;
        if (!(value >= 0)) { /* negative or NaN */
            PyErr_Format(PyExc_ValueError, "owner_cost[%zd] is %R, not a cost >= 0", c,
                         PySequence_Fast_GET_ITEM(costs, c));
            break;
        }
        by_owner_cost[c] = value;
    }
    Py_DECREF(costs);
    PyObject *owners = PyErr_Occurred() ? NULL : PySequence_Fast(owner, "owner");
    if (owners && PySequence_Fast_GET_SIZE(owners) != no)
        PyErr_Format(PyExc_ValueError, "owner: %zd entries, expected one per operator (%d)",
                     PySequence_Fast_GET_SIZE(owners), no);
    for (int o = 0; owners && o < no && !PyErr_Occurred(); o++) {
        PyObject *item = PySequence_Fast_GET_ITEM(owners, o);
        if (!PyLong_Check(item)) {
            PyErr_Format(PyExc_TypeError, "owner[%d]: %R is not an int", o, item);
            break;
        }
        long c = PyLong_AsLong(item);
        if (c == -1 && PyErr_Occurred())
            break;
        if (c < 0 || c >= num_owners) {
            PyErr_Format(PyExc_ValueError, "owner[%d]: %ld out of range 0..%zd", o, c,
                         num_owners - 1);
            break;
        }
        self->owner[o] = (int)c;
        self->op_cost[o] = by_owner_cost[c];
    }
    Py_XDECREF(owners);
    PyMem_Free(by_owner_cost);
    if (PyErr_Occurred())
        return -1;
    Csr by_owner;
    by_owner.start = PyMem_Calloc(no + 1, sizeof(int));
    by_owner.items = self->owner;
    if (!by_owner.start) {
        PyErr_NoMemory();
        return -1;
    }
    for (int o = 0; o < no; o++)
        by_owner.start[o + 1] = o + 1;
    int failed = csr_transpose(&by_owner, no, self->num_owners, &self->copies) < 0 ||
                 csr_transpose(&self->pre, no, nf, &self->precondition_of) < 0 ||
                 csr_transpose(&self->eff, no, nf, &self->achievers) < 0;
    PyMem_Free(by_owner.start);
    if (failed)
        return -1;
    self->cost = PyMem_Calloc(no ? no : 1, sizeof(double));
    self->fact_cost = PyMem_Calloc(nf, sizeof(double));
    self->op_value = PyMem_Calloc(no ? no : 1, sizeof(double));
    self->supporter = PyMem_Calloc(no ? no : 1, sizeof(int));
    self->unsatisfied = PyMem_Calloc(no ? no : 1, sizeof(int));
    self->stack = PyMem_Calloc(nf, sizeof(int));
    self->candidate_mark = PyMem_Calloc(no ? no : 1, sizeof(unsigned));
    self->owner_mark = PyMem_Calloc(self->num_owners ? self->num_owners : 1, sizeof(unsigned));
    self->supported = PyMem_Calloc(nf, sizeof(IntList));
    self->zone = PyMem_Calloc((size_t)2 * w, sizeof(uint64_t));
    if (!self->cost || !self->fact_cost || !self->op_value || !self->supporter ||
        !self->unsatisfied || !self->stack || !self->candidate_mark || !self->owner_mark ||
        !self->supported || !self->zone) {
        PyErr_NoMemory();
        return -1;
    }
    self->blocked = self->zone + w;
    self->ready = 1;
    return 0;
}

/* ---- the computation ---- */

/* o was reached with precondition value `value`: lower its effects' costs */
static inline int
relax_effects(Kernel *self, int o, double value)
{
    for (int k = self->eff.start[o]; k < self->eff.start[o + 1]; k++) {
        int e = self->eff.items[k];
        if (value < self->fact_cost[e]) {
            self->fact_cost[e] = value;
            if (heap_push(&self->heap, value, e) < 0)
                return -1;
        }
    }
    return 0;
}

/* h_max from the start facts with the justification graph (LMCutHeuristic._explore) */
static int
explore(Kernel *self, const unsigned char *state, Py_ssize_t length)
{
    int nf = self->num_facts, no = self->num_ops;
    for (int f = 0; f < nf; f++) {
        self->fact_cost[f] = HUGE_VAL;
        self->supported[f].size = 0;
    }
    for (int o = 0; o < no; o++) {
        self->op_value[o] = 0;
        self->supporter[o] = -1;
        self->unsatisfied[o] = self->pre.start[o + 1] - self->pre.start[o];
        self->cost[o] = self->op_cost[o];
    }
    self->heap.size = 0;
    self->start.size = 0;
    for (Py_ssize_t byte = 0; byte < length; byte++)
        for (int bit = 0; bit < 8; bit++)
            if (state[byte] >> bit & 1) {
                Py_ssize_t fact = byte * 8 + bit;
                if (fact >= nf || fact == self->true_fact || fact == self->goal_fact) {
                    PyErr_Format(PyExc_ValueError,
                                 "state holds fact %zd: not one of the task's %d facts, or TRUE "
                                 "or GOAL", fact, nf);
                    return -1;
                }
                int f = (int)fact;
                self->fact_cost[f] = 0;
                if (list_append(&self->start, f) < 0 || heap_push(&self->heap, 0, f) < 0)
                    return -1;
            }
    self->fact_cost[self->true_fact] = 0;
    if (list_append(&self->start, self->true_fact) < 0 ||
        heap_push(&self->heap, 0, self->true_fact) < 0)
        return -1;
    while (self->heap.size) {
        Entry top = heap_pop(&self->heap);
        int f = top.fact;
        double c = top.value;
        if (c > self->fact_cost[f])
            continue;
        for (int k = self->precondition_of.start[f]; k < self->precondition_of.start[f + 1]; k++) {
            int o = self->precondition_of.items[k];
            if (--self->unsatisfied[o])
                continue;
            /* facts come out cheapest first: f is o's costliest precondition */
            self->supporter[o] = f;
            if (list_append(&self->supported[f], o) < 0)
                return -1;
            self->op_value[o] = c;
            if (relax_effects(self, o, c + self->cost[o]) < 0)
                return -1;
        }
    }
    return 0;
}

/* lower h_max after the costs of `lowered` dropped (LMCutHeuristic._repair) */
static int
repair(Kernel *self)
{
    self->heap.size = 0;
    for (Py_ssize_t i = 0; i < self->lowered.size; i++) {
        int o = self->lowered.items[i];
        if (self->supporter[o] < 0)
            continue;
        if (relax_effects(self, o, self->op_value[o] + self->cost[o]) < 0)
            return -1;
    }
    while (self->heap.size) {
        Entry top = heap_pop(&self->heap);
        int f = top.fact;
        double c = top.value;
        if (c > self->fact_cost[f])
            continue;
        int moved = 0;
        IntList *ops = &self->supported[f];
        for (Py_ssize_t i = 0; i < ops->size; i++) {
            int o = ops->items[i];
            double best = -1;
            int best_fact = -1;
            for (int k = self->pre.start[o]; k < self->pre.start[o + 1]; k++) {
                int p = self->pre.items[k];
                double v = self->fact_cost[p];
                if (v > best) { /* the first costliest precondition becomes the supporter */
                    best = v;
                    best_fact = p;
                }
            }
            if (best_fact != f) {
                if (list_append(&self->supported[best_fact], o) < 0)
                    return -1;
                self->supporter[o] = best_fact;
                moved = 1;
            }
            else if (best >= self->op_value[o])
                continue;
            self->op_value[o] = best;
            if (relax_effects(self, o, best + self->cost[o]) < 0)
                return -1;
        }
        if (moved) {
            Py_ssize_t kept = 0;
            for (Py_ssize_t i = 0; i < ops->size; i++)
                if (self->supporter[ops->items[i]] == f)
                    ops->items[kept++] = ops->items[i];
            ops->size = kept;
        }
    }
    return 0;
}

/* one cut: the goal zone, N0, the cut and its cost (LMCutHeuristic._evaluate's loop body);
 * lowers the cut's costs and returns the cut's cost, or -1 with an exception set */
static double
cut_round(Kernel *self)
{
    int w = self->words, goal = self->goal_fact, no = self->num_ops;
    uint64_t *zone = self->zone, *blocked = self->blocked;
    memset(zone, 0, w * sizeof(uint64_t));
    SET(zone, goal);
    int top = 0;
    self->stack[top++] = goal;
    self->costly.size = 0;
    while (top) {
        int f = self->stack[--top];
        for (int k = self->achievers.start[f]; k < self->achievers.start[f + 1]; k++) {
            int o = self->achievers.items[k];
            int s = self->supporter[o];
            if (s < 0)
                continue;
            if (self->cost[o] == 0) {
                if (!HAS(zone, s)) {
                    SET(zone, s);
                    self->stack[top++] = s;
                }
            }
            else if (list_append(&self->costly, o) < 0)
                return -1;
        }
    }
    /* only the zone's costly achievers with no precondition inside can be in the cut */
    if (++self->mark == 0) {
        memset(self->candidate_mark, 0, no * sizeof(unsigned));
        memset(self->owner_mark, 0, self->num_owners * sizeof(unsigned));
        self->mark = 1;
    }
    unsigned mark = self->mark;
    Py_ssize_t left = 0;
    for (Py_ssize_t i = 0; i < self->costly.size; i++) {
        int o = self->costly.items[i];
        if (self->candidate_mark[o] == mark)
            continue;
        int inside = 0;
        for (int k = self->pre.start[o]; k < self->pre.start[o + 1] && !inside; k++)
            inside = HAS(zone, self->pre.items[k]);
        if (!inside) {
            self->candidate_mark[o] = mark;
            left++;
        }
    }
    /* N0: what the state reaches in the delete relaxation without entering the zone; an
     * operator applicable there that adds a zone fact is in the cut. Until all are found. */
    for (int o = 0; o < no; o++)
        self->unsatisfied[o] = self->pre.start[o + 1] - self->pre.start[o];
    memcpy(blocked, zone, w * sizeof(uint64_t));
    top = 0;
    for (Py_ssize_t i = 0; i < self->start.size; i++) {
        int f = self->start.items[i];
        if (!HAS(blocked, f)) {
            SET(blocked, f);
            self->stack[top++] = f;
        }
    }
    double m = HUGE_VAL;
    self->lowered.size = 0;
    while (top && left) {
        int f = self->stack[--top];
        for (int k = self->precondition_of.start[f]; k < self->precondition_of.start[f + 1]; k++) {
            int o = self->precondition_of.items[k];
            if (--self->unsatisfied[o])
                continue;
            if (self->candidate_mark[o] == mark) {
                left--;
                if (self->cost[o] < m)
                    m = self->cost[o];
                int c = self->owner[o];
                if (self->owner_mark[c] != mark) {
                    self->owner_mark[c] = mark;
                    for (int j = self->copies.start[c]; j < self->copies.start[c + 1]; j++)
                        if (list_append(&self->lowered, self->copies.items[j]) < 0)
                            return -1;
                }
                continue;
            }
            for (int j = self->eff.start[o]; j < self->eff.start[o + 1]; j++) {
                int e = self->eff.items[j];
                if (!HAS(blocked, e)) {
                    SET(blocked, e);
                    self->stack[top++] = e;
                }
            }
        }
    }
    if (!self->lowered.size) {
        PyErr_SetString(PyExc_RuntimeError, "LM-cut found an empty cut");
        return -1;
    }
    /* every copy of every cost owner in the cut pays m */
    for (Py_ssize_t i = 0; i < self->lowered.size; i++)
        self->cost[self->lowered.items[i]] -= m;
    return m;
}

/* seconds on a monotonic clock (its origin is arbitrary: only differences are used) */
static double
monotonic_seconds(void)
{
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (double)now.tv_sec + now.tv_nsec * 1e-9;
}

static PyObject *
Kernel_evaluate(Kernel *self, PyObject *args)
{
    if (!self->ready) {
        PyErr_SetString(PyExc_RuntimeError, "Kernel is not initialised");
        return NULL;
    }
    PyObject *arg;
    double seconds = HUGE_VAL;
    if (!PyArg_ParseTuple(args, "O|d:evaluate", &arg, &seconds))
        return NULL;
    char *state;
    Py_ssize_t length;
    if (PyBytes_AsStringAndSize(arg, &state, &length) < 0)
        return NULL;
    /* the time budget is relative, so this clock need not be the caller's */
    double deadline = seconds == HUGE_VAL ? HUGE_VAL : monotonic_seconds() + seconds;
    if (explore(self, (const unsigned char *)state, length) < 0)
        return NULL;
    int goal = self->goal_fact;
    if (self->fact_cost[goal] == HUGE_VAL)
        return PyFloat_FromDouble(HUGE_VAL);
    double h_max = self->fact_cost[goal], h = 0;
    while (self->fact_cost[goal] > 0) {
        if (deadline != HUGE_VAL && monotonic_seconds() > deadline)
            Py_RETURN_NONE;
        double m = cut_round(self);
        if (m < 0 || repair(self) < 0)
            return NULL;
        h += m;
    }
    /* with conditional effects the cuts can sum to less than h_max: take the better bound */
    return PyFloat_FromDouble(h > h_max ? h : h_max);
}

static PyMethodDef Kernel_methods[] = {
    {"evaluate", (PyCFunction)Kernel_evaluate, METH_VARARGS,
     "evaluate(state: bytes, seconds: float = inf) -> float | None: the LM-cut value of a "
     "little-endian fact bitset; None when it takes more than `seconds`."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "planner.heuristics._lmcut.Kernel",
    .tp_doc = PyDoc_STR("LM-cut on a goal-relevant relaxed task, compiled."),
    .tp_basicsize = sizeof(Kernel),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Kernel_init,
    .tp_dealloc = (destructor)Kernel_dealloc,
    .tp_methods = Kernel_methods,
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "planner.heuristics._lmcut",
    .m_doc = "LM-cut's per-state computation, compiled (see lmcut.py).",
    .m_size = -1,
};

PyMODINIT_FUNC
PyInit__lmcut(void)
{
    if (PyType_Ready(&KernelType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m)
        return NULL;
    Py_INCREF(&KernelType);
    if (PyModule_AddObject(m, "Kernel", (PyObject *)&KernelType) < 0) {
        Py_DECREF(&KernelType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}

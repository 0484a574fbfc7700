"""
make_specs.py: the spec corpus of tests/api/test_desc.c (specs.jsonl), written once when
the specs' validation moved to the field descriptions (api/desc.h): every spec literal
of tests/api/*.c and tests/figures/specs/, then each field of each kind set to a range of
valid, boundary and wrong values. expected.txt holds, per line, "OK <canonical text>" or
"ERR <status> <type> <pointer>"; it was written by the validators before the rewrite and
every canonical text (856 of them) came out byte-identical after it. 117 lines changed on
purpose: winding 0.5 is now invalid-type (an integer field, as every other), and a
continuation with from or to missing reports that first (specs with two errors).

usage (from the project root): python3 tests/api/corpus/make_specs.py > tests/api/corpus/specs.jsonl
"""
import glob, json, re, sys

def extract():
    specs = []
    for f in sorted(glob.glob('tests/api/*.c')):
        src = open(f).read()
        for m in re.finditer(r'((?:"(?:[^"\\\n]|\\.)*"\s*)+)', src):
            s = ''.join(re.findall(r'"((?:[^"\\\n]|\\.)*)"', m.group(1)))
            try:
                s = bytes(s, 'utf-8').decode('unicode_escape')
            except Exception:
                continue
            if s.startswith('{') and '"kind"' in s:
                specs.append(s)
    for f in sorted(glob.glob('tests/figures/specs/*.json')):
        specs.append(json.dumps(json.load(open(f))))
    return specs

raw = extract()
out=list(raw)
def add(d): out.append(json.dumps(d))
bases={
 "simulate": {"kind":"simulate"},
 "bifurcation": {"kind":"bifurcation","count":3,"transient_periods":5,"sample_periods":4},
 "lyapunov": {"kind":"lyapunov","periods":10,"transient_periods":2},
 "stability": {"kind":"stability"},
 "ihb": {"kind":"ihb"},
}
vals=[None, True, "x", [1], {}, -1, 0, 0.5, 1, 2, 3, 1e-15, 1e-14, 1e-13, 1e-7, 0.1, 0.2, 0.95, 0.96, 1.5, 16, 64, 65, 100, 255, 256, 1000, 4096, 4097, 65536, 65537, 1e6, 1e7, 1e9, 1e10, -0.0, 2.5, 1e300]
fields={
 "simulate": ["t_end","transient","initial","output/max_points","output/spectrum","output/spectrum/component","output/spectrum/segments","output/spectrum/overlap","output/spectrum/samples","output/spectrum/max_bins","output/bogus","integrator/error","integrator/method","integrator/rtol","integrator/atol","integrator/hmax","integrator/h","integrator/estimate","bogus","model/gamma","model/eta","model/k1","model/J11","model/J12","model"],
 "bifurcation": ["parameter","from","to","count","values","mode","initial","transient_periods","sample_periods","wrap","period_tol","lyapunov","integrator/method","integrator/rtol","integrator/atol","integrator/h","integrator/hmax","integrator/error","integrator/estimate","model/eta"],
 "lyapunov": ["initial","transient_periods","periods","renormalize","blocks","sweep","sweep/parameter","sweep/from","sweep/to","sweep/count","sweep/values","sweep/mode","sweep/bogus","integrator/method","integrator/rtol","integrator/h"],
 "stability": ["integrator","integrator/method","integrator/rtol","integrator/atol","chart","chart/gamma","chart/eta","chart/gamma/from","chart/gamma/to","chart/gamma/count","chart/eta/from","chart/eta/count","chart/bogus","model/gamma","model/eta"],
 "ihb": ["q","method","harmonics","truncation_tol","winding","initial","transient_periods","guess","coefficients","coefficients/x1","coefficients/x2","tol","max_points","hill_harmonics","integrator/method","integrator/rtol","integrator/atol","integrator/h","continuation","continuation/parameter","continuation/from","continuation/to","continuation/max_points","continuation/max_period","continuation/on","from_job"],
}
def setp(d, path, v):
    parts=path.split('/'); o=d
    for p in parts[:-1]:
        if not isinstance(o.get(p),dict): o[p]={}
        o=o[p]
    o[parts[-1]]=v
extra_vals={
 "initial":[[1,3,0],[0,0,0.6],[1,2],[1,2,"a"],[1e9,0,0],[-2,-3,-2]],
 "values":[[2.7],[2.5,2.6],[],[2.7,"x"],[-100,2]],
 "sweep/values":[[2.7],[2.5,2.6],[]],
 "mode":["follow","fixed","other"], "sweep/mode":["follow","fixed","x"],
 "parameter":["gamma","eta","k1","J11","nope"], "sweep/parameter":["gamma","eta","k1","nope"],
 "continuation/parameter":["gamma","eta","nope"],
 "integrator/method":["dop853","dopri5","rk4","rk8pd","msbdf","nope"],
 "integrator/estimate":["none","prefix","full","x"],
 "method":["ihb","shooting","x"], "guess":["trajectory","shooting","x"], "continuation/on":["shooting","ihb","x"],
 "coefficients":[{"x1":[0,0,0],"x2":[3,0.1,0]}, {"x1":[0,0],"x2":[0,0]}, {"x1":[0],"x2":[1]}],
 "coefficients/x1":[[0,0,0],[1]],
 "sweep":[{"from":2.6,"to":2.7,"count":2},{"values":[2.7]}],
 "chart":[{"gamma":{"from":0,"to":1,"count":2},"eta":{"from":5,"to":6,"count":2}}],
 "chart/gamma":[{"from":0,"to":1,"count":2}],
 "continuation":[{"from":2.6,"to":2.8},{"from":2.6,"to":2.8,"on":"ihb"},{"from":2.8,"to":2.9}],
 "output/spectrum":[{},{"component":1},{"segments":4,"overlap":0.25}],
 "model":[{"gamma":3.0},{"J12":0,"J13":0,"J23":0},{"J11":-1}],
 "from_job":["abc"],
}
for k,b in bases.items():
    add(b)
    for f in fields[k]:
        for v in vals+extra_vals.get(f,[]):
            d=json.loads(json.dumps(b)); setp(d,f,v); add(d)
# combos
add({"kind":"simulate","t_end":100,"transient":50,"output":{"spectrum":{}}})
add({"kind":"simulate","t_end":5000,"transient":100,"output":{"spectrum":{"component":0,"segments":2}}})
add({"kind":"simulate","integrator":{"method":"rk4","h":0.01},"t_end":50})
add({"kind":"simulate","integrator":{"method":"rk4"},"t_end":50})
add({"kind":"simulate","integrator":{"rtol":1e-8}})
add({"kind":"simulate","integrator":{"method":"dopri5","hmax":0.1,"estimate":"full"}})
add({"kind":"bifurcation","from":2.6,"to":2.7,"count":1})
add({"kind":"bifurcation","from":2.7,"to":2.7,"count":1})
add({"kind":"bifurcation","parameter":"eta","from":0.1,"to":0.2,"count":3})
add({"kind":"bifurcation","parameter":"eta","from":0.1})
add({"kind":"bifurcation","values":[2.5],"from":2})
add({"kind":"bifurcation","count":2001,"transient_periods":3000})
add({"kind":"lyapunov","sweep":{"parameter":"k1","values":[0.1,0.2],"mode":"fixed"}})
add({"kind":"lyapunov","renormalize":1.0})
add({"kind":"lyapunov","periods":1,"blocks":100})
add({"kind":"ihb","q":2,"harmonics":128,"winding":0,"guess":"shooting"})
add({"kind":"ihb","method":"shooting","coefficients":{"x1":[0,0,0],"x2":[3,0,0]}})
add({"kind":"ihb","q":64,"continuation":{"from":2.6,"to":2.8}})
add({"kind":"stability","chart":{"gamma":{"from":0,"to":3,"count":201},"eta":{"from":0.01,"to":5,"count":201}}})
add({"kind":"stability","chart":{"gamma":{"from":1,"to":0,"count":2},"eta":{"from":5,"to":6,"count":2}}})
add({"kind":"stability","chart":{"gamma":{"from":0,"to":1},"eta":{"from":5,"to":6,"count":2}}})
add({"kind":"stability","model":{"gamma":50,"eta":0.01}})
add({"kind":"nope"}); add({}); add({"kind":3})
seen=set()
for s in out:
    if s in seen: continue
    seen.add(s); sys.stdout.write(s+'\n')

"""The levers of the direct F1-NN, one at a time: leave-track-out RMSE/MAE against the expert lines.

    RACEBENCH_DATA=../shared/data nice -n 5 python benchmarks/f1nn_levers.py [key=value ...]

An exploration harness (docs/f1nn.md, "Levers"): the network of racebench/f1nn/lapnet.py
(1x1 in, residual dilated convolutions, 1x1 out) trained for a fixed number of steps on the
5 folds' 8 training tracks (useval=1: also on their 2 validation tracks), scored on the held-out
tracks (and on the validation tracks: ``val``) after the same 40 m low-pass and corridor
pull-back as the library. Keys (default): steps (300) of 16 crops of crop (512) samples, ch (32),
dil (1,2,4,8,16,32,64), scales (none: sigma of smoothed-kappa channels), wscales (none: the same
for the borders), mirror (1: mirror augmentation), sym (0: mirror-equivariant network),
out (d | corr: d = centre of the corridor + tanh(y) x its half width), loss (mse | l1 | curv),
lr (3e-3), wd (1e-4), ens (1: seeds per fold, averaged), seed (0), folds (0,1,2,3,4),
useval (0), cw (100: weight of the second-difference term of loss=curv), cut (40: low-pass
cutoff [m], 0: none), posts (0:0: corner:pull,... of the path-curvature pull,
racebench.f1nn.inference.path_lowpass without bounds, as in the rounds it measured: the library
now bounds it by the corridor, benchmarks/f1nn_postprocess.py; one summary line each), save / load (a .pt file of the
trained networks: load skips the training). Without keys: the baseline row of the docs' table.
Prints a line per held-out track and one summary line, with the QSS lap of the ``f1`` vehicle on
the line against that on the expert line [%] (held-out: mean and max; val: mean).
"""
import sys, time
import numpy as np, torch
from torch import nn
from torch.nn import functional as F
from racebench.f1nn.crossval import make_folds, line_errors
from racebench.f1nn.inference import path_lowpass, periodic_gaussian, into_corridor
from racebench.f1nn.features import SAMPLE_STEP_M
from racebench.qss import solve_qss
from racebench.raceline import Raceline
from racebench.vehicle import load_vehicle

torch.set_num_threads(1)
from racebench.f1nn.data import load_expert_tracks
tracks = {t.name: t for t in load_expert_tracks()}
names = sorted(tracks)
vehicle = load_vehicle('racebench/plugins/vehicles/f1.toml')

def qss_pct(et, d):
    """QSS lap on ``d`` against that on the expert line [%]."""
    lap = lambda line: solve_qss(Raceline(et.track, line), vehicle).lap_time_s
    return (lap(d) / lap(et.d_expert_m) - 1) * 100
args = dict(a.split('=') for a in sys.argv[1:])
STEPS = int(args.get('steps', 300)); CH = int(args.get('ch', 32)); DIL = [int(x) for x in args.get('dil', '1,2,4,8,16,32,64').split(',')]
SCALES = [float(x) for x in args.get('scales', '').split(',') if x]
MIRROR = int(args.get('mirror', 1)); LR = float(args.get('lr', 3e-3)); CROP = int(args.get('crop', 512))
LOSS = args.get('loss', 'mse'); SEED = int(args.get('seed', 0)); FOLDS = [int(x) for x in args.get('folds', '0,1,2,3,4').split(',')]
CW = float(args.get('cw', 100)); CUT = float(args.get('cut', 40))
POSTS = [tuple(float(v) for v in p.split(':')) for p in args.get('posts', '0:0').split(',')]
ENS = int(args.get('ens', 1)); OUT = args.get('out', 'd'); WSC = [float(x) for x in args.get('wscales', '').split(',') if x]; WD = float(args.get('wd', 1e-4)); SYM = int(args.get('sym', 0))

def feats(kappa, wl, wr):
    cols = [kappa * 50, wl / 10, wr / 10]
    for s in SCALES:
        cols.append(periodic_gaussian(kappa, s) * 50 * np.sqrt(s))
    for s in WSC:
        cols += [periodic_gaussian(wl, s) / 10, periodic_gaussian(wr, s) / 10]
    return np.stack(cols).astype(np.float32)

def lap_arrays(et, mirror=False):
    t = et.track
    k, wl, wr, d = t.kappa_radpm, t.w_left_m, t.w_right_m, et.d_expert_m
    if mirror:
        k, wl, wr, d = -k, wr, wl, -d
    return feats(k, wl, wr), (d / 10).astype(np.float32)

class Net(nn.Module):
    def __init__(self, cin):
        super().__init__()
        self.inp = nn.Conv1d(cin, CH, 1)
        self.convs = nn.ModuleList([nn.Conv1d(CH, CH, 3, dilation=d) for d in DIL])
        self.out = nn.Conv1d(CH, 1, 1)
        self.R = sum(DIL)
    def forward(self, x):
        if not SYM:
            return self.f(x)
        xm = torch.cat([-x[:, :1], x[:, 2:3], x[:, 1:2], -x[:, 3:]], 1) if not WSC else None
        return 0.5 * (self.f(x) - self.f(xm))
    def f(self, x):  # (B, C, L+2R) -> (B, L)
        h = self.inp(x)
        for c in self.convs:
            d = c.dilation[0]
            h = h[:, :, d:-d] + F.relu(c(h))
        y = self.out(h)[:, 0]
        if OUT == 'corr':
            xc = x[:, :, self.R:-self.R]
            wl, wr = xc[:, 1] * 10, xc[:, 2] * 10
            y = ((wl - wr) / 2 + torch.tanh(y) * ((wl + wr) / 2 - 1.25)) / 10
        return y

def predict(models, et, corner=0.0, pull=0.0):
    t = et.track
    x, _ = lap_arrays(et)
    R = models[0].R
    xp = np.concatenate([x[:, -R:], x, x[:, :R]], axis=1)
    with torch.inference_mode():
        y = np.mean([m(torch.from_numpy(xp)[None])[0].numpy() for m in models], axis=0) * 10
    y = path_lowpass(y, t.kappa_radpm, SAMPLE_STEP_M, CUT, corner, pull)
    return into_corridor(t, y, 2.5, 40.0)

def train(train_names, seed):
    torch.manual_seed(seed); rng = np.random.default_rng(seed)
    data = [lap_arrays(tracks[n], m) for n in train_names for m in ((False, True) if MIRROR else (False,))]
    net = Net(data[0][0].shape[0]); R = net.R
    opt = torch.optim.AdamW(net.parameters(), lr=LR, weight_decay=WD)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=LR, total_steps=STEPS)
    B = 16
    for step in range(STEPS):
        xs, ys = [], []
        for b in range(B):
            x, y = data[rng.integers(len(data))]
            n = x.shape[1]; s0 = rng.integers(n)
            idx = (s0 + np.arange(-R, CROP + R)) % n
            xs.append(x[:, idx]); ys.append(y[idx[R:-R]])
        xb, yb = torch.from_numpy(np.stack(xs)), torch.from_numpy(np.stack(ys))
        p = net(xb)
        if LOSS == 'mse':
            loss = F.mse_loss(p, yb)
        elif LOSS == 'l1':
            loss = F.smooth_l1_loss(p, yb, beta=0.1)
        elif LOSS == 'curv':  # plus second-difference match (curvature-aware)
            d2 = lambda v: v[:, 2:] - 2 * v[:, 1:-1] + v[:, :-2]
            loss = F.mse_loss(p, yb) + CW * F.mse_loss(d2(p), d2(yb))
        opt.zero_grad(); loss.backward(); opt.step(); sched.step()
    net.eval()
    return net

def summary(models_by_fold, corner, pull):
    """Per held-out track rows and one summary line for one post-processing (corner, pull)."""
    rows, vrows, vq = {}, [], []
    for f in folds:
        if f.index not in models_by_fold: continue
        models = models_by_fold[f.index]
        for n in f.val:
            d = predict(models, tracks[n], corner, pull)
            vrows.append(line_errors(d, tracks[n].d_expert_m, 'nn')['nn_rmse_m']); vq.append(qss_pct(tracks[n], d))
        for n in f.held_out:
            if n in rows: continue
            d = predict(models, tracks[n], corner, pull)
            rows[n] = {**line_errors(d, tracks[n].d_expert_m, 'nn'), **line_errors(tracks[n].d_mc_m, tracks[n].d_expert_m, 'mc'),
                       'qss': qss_pct(tracks[n], d)}
    r = np.array([[v['nn_rmse_m'], v['nn_mae_m'], v['mc_rmse_m'], v['mc_mae_m'], v['qss']] for v in rows.values()])
    return rows, (f"{args} post {corner:g}:{pull:g} n={len(rows)} RMSE {r[:,0].mean():.3f} (mc {r[:,2].mean():.3f}) "
                  f"MAE {r[:,1].mean():.3f} (mc {r[:,3].mean():.3f}) beat_rmse {(r[:,0]<r[:,2]).sum()} "
                  f"beat_mae {(r[:,1]<r[:,3]).sum()} qss {r[:,4].mean():+.2f} % (abs {np.abs(r[:,4]).mean():.2f}, "
                  f"max {r[:,4].max():+.2f}) val {np.mean(vrows):.3f} val_qss {np.mean(vq):+.2f} %")

t0 = time.time()
folds = make_folds(names, seed=0)
if 'load' in args:  # models saved by an earlier run (save=...): only the post-processing changes
    models_by_fold = {}
    for k, sds in torch.load(args['load']).items():
        models_by_fold[k] = []
        for sd in sds:
            m = Net(sd['inp.weight'].shape[1]); m.load_state_dict(sd); m.eval(); models_by_fold[k].append(m)
else:
    models_by_fold = {f.index: [train(f.train + f.val if args.get('useval', '0') == '1' else f.train, SEED + e)
                                for e in range(ENS)] for f in folds if f.index in FOLDS}
    if 'save' in args:
        torch.save({k: [m.state_dict() for m in ms] for k, ms in models_by_fold.items()}, args['save'])
print(f"trained in {time.time()-t0:.0f}s")
import os
for post in POSTS:
    rows, line = summary(models_by_fold, *post)
    if post == POSTS[0]:
        for n, v in sorted(rows.items()):
            print(f"{n:12s} nn {v['nn_rmse_m']:.2f} {v['nn_mae_m']:.2f}  mc {v['mc_rmse_m']:.2f} {v['mc_mae_m']:.2f}  qss {v['qss']:+.2f} %")
    print(line, flush=True)
print(f"load average {os.getloadavg()[0]:.2f} (1 min); {time.time()-t0:.0f}s")

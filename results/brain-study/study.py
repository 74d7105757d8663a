#!/usr/bin/env python3
"""How separable are the six visual classes of `bismarc train`, whatever the classifier?

Reads the pairs `bismarc train` writes with BISMARC_TRAIN_RAW=DIR and prints,
for several feature maps of the pairs, the held-out recall of three
classifiers trained on the training pairs (1-NN, 5-NN, ridge regression
one-vs-rest) and ridge's recall per class; then how well two single cues tell
goal pairs from the rest (ROC area). Needs numpy.

    mkdir -p /tmp/pairs
    BISMARC_TRAIN_RAW=/tmp/pairs bismarc train --pairs 500 --seed 11 --out /tmp/pairs/m.bsom
    python3 results/brain-study/study.py /tmp/pairs
"""
import sys
import numpy as np

W, H = 256, 128
CLASSES = ["clear", "left", "right", "total", "centered", "goal"]


def load(d, name):
    labels = np.fromfile(f"{d}/{name}-labels.bin", dtype=np.uint8)
    images = np.fromfile(f"{d}/{name}-images.bin", dtype=np.uint8).reshape(len(labels), 2, H, W)
    return images, labels


def haar(a):
    p, q, r, s = a[..., 0::2, 0::2], a[..., 0::2, 1::2], a[..., 1::2, 0::2], a[..., 1::2, 1::2]
    return (p + q + r + s) / 4, (p + q - r - s) / 4, (p - q + r - s) / 4


def box(b, r):
    """Zero-padded box mean over (2r+1)^2 of the last two axes, as rover/src/vision/pool.rs."""
    p = np.pad(b, [(0, 0)] * (b.ndim - 2) + [(r, r), (r, r)])
    c = np.concatenate([np.zeros(p.shape[:-1] + (1,)), p.cumsum(-1)], -1)
    s = c[..., 2 * r + 1:] - c[..., : -2 * r - 1]
    c = np.concatenate([np.zeros(s.shape[:-2] + (1,) + s.shape[-1:]), s.cumsum(-2)], -2)
    return (c[..., 2 * r + 1:, :] - c[..., : -2 * r - 1, :]) / (2 * r + 1) ** 2


def wavelet(images, power=1.0, shrink=0.05):
    """The rover's vector (rover/src/vision): |detail|/128, shrunk, pooled, row-weighted; `power` < 1 lifts weak edges."""
    x, bands = images.astype(np.float32), {}
    for level in (1, 2):
        x, hd, vd = haar(x)
        rows = 1 << level
        y = np.arange(hd.shape[-2]) * rows + rows // 2 + 0.5
        weight = (0.25 + 0.75 * np.clip((y / H - 0.3) / 0.1, 0, 1))[:, None]
        bands[level] = [box(np.maximum(np.abs(d) / 128 - shrink, 0) ** power, max(12 >> level, 1)) * weight for d in (hd, vd)]
    n = len(images)
    return np.concatenate([b[:, i].reshape(n, -1) for i in range(2) for level in (1, 2) for b in bands[level]], 1)


def pixels(images, f):
    n = len(images)
    return (images.astype(np.float32) / 255).reshape(n, 2, H // f, f, W // f, f).mean((3, 5)).reshape(n, -1)


def dark(images, f):
    n = len(images)
    return (images < 128).astype(np.float32).reshape(n, 2, H // f, f, W // f, f).mean((3, 5)).reshape(n, -1)


def fields(images):
    """The share of dark pixels under the horizon in the three parts of the view the labels use:
    bearings -55..-15, -15..15 and 15..55 degrees are columns 42..112, 112..143 and 143..213 of the
    130-degree camera (x = 128 + 59.7 tan b)."""
    low = images[:, 0, 60:] < 110
    return np.stack([low[:, :, a:b].mean((1, 2)) for a, b in ((42, 112), (112, 143), (143, 213))], 1).astype(np.float32)


def sq(a, b):
    return (a * a).sum(1)[:, None] + (b * b).sum(1)[None] - 2 * a @ b.T


def ridge(xt, lt, xh, lam=1.0):
    mu = xt.mean(0)
    a = xt - mu
    g = a @ a.T
    alpha = np.linalg.solve(g + g.trace() / len(g) * lam * np.eye(len(g)), np.eye(6)[lt] - 1 / 6)
    return ((xh - mu) @ a.T @ alpha).argmax(1)


def roc_area(score, positive):
    rank = np.empty(len(score))
    rank[np.argsort(score)] = np.arange(len(score))
    p, n = positive.sum(), (~positive).sum()
    return (rank[positive].sum() - p * (p - 1) / 2) / (p * n)


def main(d):
    tr, lt = load(d, "train")
    ho, lh = load(d, "heldout")
    print(f"pairs per class: train {np.bincount(lt, minlength=6).tolist()}, held-out {np.bincount(lh, minlength=6).tolist()}")
    print(f"{'features':<40} {'1-NN':>6} {'5-NN':>6} {'ridge':>6}   ridge per class ({', '.join(CLASSES)})")
    maps = [
        ("3 numbers: dark share per field", fields),
        ("wavelet vector (the rover's)", wavelet),
        ("wavelet, sqrt of |detail|", lambda a: wavelet(a, 0.5, 0.01)),
        ("gray pixels, 4x4 means", lambda a: pixels(a, 4)),
        ("dark pixels (<128), 8x8 share", lambda a: dark(a, 8)),
    ]
    for name, f in maps:
        xt, xh = f(tr), f(ho)
        d2 = sq(xh, xt)
        nn1 = (lt[d2.argmin(1)] == lh).mean()
        nn5 = (np.array([np.bincount(lt[k], minlength=6).argmax() for k in np.argsort(d2, 1)[:, :5]]) == lh).mean()
        p = ridge(xt, lt, xh)
        per = [f"{((p == c) & (lh == c)).sum()}/{(lh == c).sum()}" for c in range(6)]
        print(f"{name[:40]:<40} {nn1:6.3f} {nn5:6.3f} {(p == lh).mean():6.3f}   {' '.join(per)}")
    goal = lt == 5
    _, _, vd = haar(tr[:, 0].astype(np.float32))
    c = np.concatenate([np.zeros((len(vd), 1, vd.shape[2])), np.abs(vd).cumsum(1)], 1)
    upright = ((c[:, 6:] - c[:, :-6]) / 6).reshape(len(vd), -1).max(1)
    brightest = tr[:, 0, 40:80].reshape(len(tr), -1).max(1)
    print(f"goal against the rest, ROC area of one cue (0.5: none): strongest 6-row vertical edge {roc_area(upright, goal):.2f}, "
          f"brightest pixel near the horizon {roc_area(brightest.astype(float), goal):.2f}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])

"""Training loop of the layout-1d network on synthetic rooms.

``python -m parse3d_train.train DATA_DIR --epochs 30 --out runs/layout1d`` trains
:class:`~parse3d_train.model.CompactHorizonNet` on a folder written by :func:`parse3d_train.dataset.generate`
(``--generate N`` renders N rooms first with ``parse3d synth-room``) with HorizonNet's losses (L1 on the
boundary, binary cross-entropy on the corner targets), Adam, and writes ``last.pt``, ``best.pt`` (lowest
validation loss) and ``layout-1d.onnx`` (the best checkpoint, exported with the contract metadata).
"""

from __future__ import annotations

import argparse
import os


def losses(model, batch, device):
    """``(total, boundary L1, corner BCE)`` of one batch."""
    from torch.nn import functional as F

    x, bon, cor = (t.to(device) for t in batch)
    pred_bon, pred_cor = model(x)
    l_bon = F.l1_loss(pred_bon, bon)
    l_cor = F.binary_cross_entropy_with_logits(pred_cor, cor)
    return l_bon + l_cor, l_bon, l_cor


def main(argv=None) -> None:
    """Command-line entry point; see the module docstring."""
    import torch
    from torch.utils.data import DataLoader, random_split

    from .dataset import SynthRooms, generate
    from .export import export_layout_1d
    from .model import CompactHorizonNet, parameter_count

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("data")
    ap.add_argument("--generate", type=int, default=0, help="render this many synthetic rooms into DATA first")
    ap.add_argument("--parse3d", default="parse3d", help="the parse3d executable")
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--batch", type=int, default=4)
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--val-fraction", type=float, default=0.1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="runs/layout1d")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    torch.manual_seed(args.seed)
    if args.generate:
        generate(args.data, range(args.generate), parse3d=args.parse3d)
    data = SynthRooms(args.data, augment=True, seed=args.seed)
    n_val = max(1, int(len(data) * args.val_fraction))
    train_set, val_set = random_split(data, [len(data) - n_val, n_val], generator=torch.Generator().manual_seed(0))
    train = DataLoader(train_set, batch_size=args.batch, shuffle=True, num_workers=args.workers, drop_last=True)
    val = DataLoader(val_set, batch_size=args.batch, num_workers=args.workers)
    device = "cuda" if torch.cuda.is_available() else "cpu"
    model = CompactHorizonNet().to(device)
    print(f"{parameter_count(model) / 1e6:.2f} M parameters, {len(train_set)} train / {n_val} val, on {device}")
    opt = torch.optim.Adam(model.parameters(), lr=args.lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(1, args.epochs))
    os.makedirs(args.out, exist_ok=True)
    best = float("inf")
    for epoch in range(args.epochs):
        model.train()
        for batch in train:
            loss, _, _ = losses(model, batch, device)
            opt.zero_grad()
            loss.backward()
            opt.step()
        sched.step()
        model.eval()
        total, n = 0.0, 0
        with torch.no_grad():
            for batch in val:
                loss, _, _ = losses(model, batch, device)
                total += float(loss) * len(batch[0])
                n += len(batch[0])
        val_loss = total / max(n, 1)
        print(f"epoch {epoch + 1}/{args.epochs}: val loss {val_loss:.4f}")
        state = {"model": model.state_dict(), "epoch": epoch + 1, "val_loss": val_loss}
        torch.save(state, os.path.join(args.out, "last.pt"))
        if val_loss < best:
            best = val_loss
            torch.save(state, os.path.join(args.out, "best.pt"))
    model.load_state_dict(torch.load(os.path.join(args.out, "best.pt"), map_location="cpu")["model"])
    export_layout_1d(model.cpu(), os.path.join(args.out, "layout-1d.onnx"))
    print(os.path.join(args.out, "layout-1d.onnx"))


if __name__ == "__main__":
    main()

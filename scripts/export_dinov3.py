#!/usr/bin/env python3
"""Export a DINOv3 ViT (patch 16) to TorchScript for lidarpr's C++ model module.

The module names match the official flat state_dict (e.g.
``dinov3_vitb16_pretrain_lvd1689m-73cec8be.pth``), which is loaded with ``strict=True``.
Without weights, ``--random-init`` builds the same architecture with seeded random
weights: tests, benchmarks and the quickstart use that, since weights cannot be
downloaded everywhere.

The written file (``torch.jit.script``, any B, H, W that are multiples of 16) has
  forward(x)        x: [B, 3, H, W] float32, ImageNet-normalised
                    -> final-norm patch-token map [B, C, H/16, W/16] (registers excluded)
  forward_tokens(x) -> (cls [B, C], patch map [B, C, H/16, W/16])
and the attributes patch_size, embed_dim, num_heads, depth, num_storage_tokens,
mean, std (ImageNet, RGB), arch and contract_version, which lidarpr checks at load.

Runs on PyTorch 1.13 and 2.x. Architecture: ../shared/docs/dinov3-architecture.md.

Examples:
  /usr/bin/python3 scripts/export_dinov3.py --random-init --preset tiny --seed 1024 -o tiny.pt
  /usr/bin/python3 scripts/export_dinov3.py --weights dinov3_vitb16_pretrain_lvd1689m-73cec8be.pth \
      -o models/dinov3_vitb16.pt
"""

import argparse
import math
import os
import sys
from typing import List, Tuple

PATCH_SIZE = 16
# name: (embed_dim, depth, heads, mlp hidden)
PRESETS = {
    "tiny": (64, 2, 2, 256),
    "vits16": (384, 12, 6, 1536),
    "vitb16": (768, 12, 12, 3072),
    "vitl16": (1024, 24, 16, 4096),
}


def parse_size(text: str) -> Tuple[int, int]:
    try:
        h, w = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size '{text}' is not HxW (e.g. 96x512)")
    if h <= 0 or w <= 0 or h % PATCH_SIZE or w % PATCH_SIZE:
        raise argparse.ArgumentTypeError(f"size '{text}' must be positive multiples of {PATCH_SIZE}")
    return h, w


def parse_arguments() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--weights", help="official DINOv3 state_dict (.pth)")
    source.add_argument("--random-init", action="store_true", help="seeded random weights")
    parser.add_argument("--preset", choices=sorted(PRESETS), help="architecture (random init; "
                        "with --weights it must match the checkpoint)")
    parser.add_argument("--seed", type=int, default=1024, help="seed of the random weights")
    parser.add_argument("-o", "--output", required=True, help="TorchScript file to write")
    parser.add_argument("--check-sizes", type=parse_size, nargs="+", default=[(64, 64), (48, 80)],
                        help="sizes HxW of the scripted-vs-eager check (default 64x64 48x80)")
    parser.add_argument("--tolerance", type=float, default=1e-4,
                        help="largest accepted scripted-vs-eager difference (fp32)")
    args = parser.parse_args()
    if args.random_init and not args.preset:
        parser.error("--random-init needs --preset")
    if args.weights and not os.path.isfile(args.weights):
        parser.exit(2, f"export_dinov3: weights file '{args.weights}' does not exist\n")
    return args


# Command-line mistakes are reported before the (slow) torch import.
ARGS = parse_arguments() if __name__ == "__main__" else None

# TorchScript writes a module's constants in the order of a Python set of their names,
# which string-hash randomisation shuffles per process: the same weights would give files
# of other bytes, and checksums (checkpoints, `lidarpr pretrain`'s reuse) would differ.
# Fixed string hashing makes an export byte-for-byte reproducible.
if __name__ == "__main__" and os.environ.get("PYTHONHASHSEED") != "0":
    os.execve(sys.executable, [sys.executable] + sys.argv, {**os.environ, "PYTHONHASHSEED": "0"})

import torch  # noqa: E402
import torch.nn as nn  # noqa: E402
import torch.nn.functional as F  # noqa: E402

CONTRACT_VERSION = 1
IMAGENET_MEAN = [0.485, 0.456, 0.406]
IMAGENET_STD = [0.229, 0.224, 0.225]

STORAGE_TOKENS = 4
ROPE_BASE = 100.0
LAYER_NORM_EPS = 1e-5


class PatchEmbed(nn.Module):
    def __init__(self, dim: int):
        super().__init__()
        self.proj = nn.Conv2d(3, dim, kernel_size=PATCH_SIZE, stride=PATCH_SIZE)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.proj(x)  # [B, C, h, w]


class RopeEmbedding(nn.Module):
    """Axial RoPE tables (eval form: no coordinate rescale or jitter, which are train-only)."""

    def __init__(self, head_dim: int):
        super().__init__()
        quarter = head_dim // 4
        periods = ROPE_BASE ** (2.0 * torch.arange(quarter, dtype=torch.float64) / (head_dim // 2))
        # Overwritten by the checkpoint's (bf16-rounded) values when weights are loaded.
        self.register_buffer("periods", periods.float())

    def forward(self, h: int, w: int) -> Tuple[torch.Tensor, torch.Tensor]:
        device = self.periods.device
        coords_h = (torch.arange(h, device=device, dtype=torch.float32) + 0.5) / h
        coords_w = (torch.arange(w, device=device, dtype=torch.float32) + 0.5) / w
        # meshgrid(indexing="ij") written with expand (the keyword is missing on old releases).
        grid_y = coords_h.view(h, 1).expand(h, w)
        grid_x = coords_w.view(1, w).expand(h, w)
        coords = torch.stack([grid_y, grid_x], dim=-1).reshape(h * w, 2)  # (y, x)
        coords = 2.0 * coords - 1.0
        angles = 2.0 * math.pi * coords.unsqueeze(-1) / self.periods.view(1, 1, -1)
        angles = angles.flatten(1)  # [hw, head_dim / 2]
        angles = torch.cat([angles, angles], dim=-1)  # [hw, head_dim]
        return torch.sin(angles), torch.cos(angles)


def rotate_half(x: torch.Tensor) -> torch.Tensor:
    half = x.shape[-1] // 2
    x1 = x[..., :half]
    x2 = x[..., half:]
    return torch.cat([-x2, x1], dim=-1)


def apply_rope(x: torch.Tensor, sin: torch.Tensor, cos: torch.Tensor) -> torch.Tensor:
    return x * cos + rotate_half(x) * sin


class LinearKMaskedBias(nn.Linear):
    """qkv projection whose bias is multiplied by the saved `bias_mask` (zeros for K)."""

    def __init__(self, in_features: int, out_features: int):
        super().__init__(in_features, out_features, bias=True)
        self.register_buffer("bias_mask", torch.full((out_features,), float("nan")))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.linear(x, self.weight, self.bias * self.bias_mask)


class Attention(nn.Module):
    def __init__(self, dim: int, heads: int, prefix_tokens: int):
        super().__init__()
        self.heads = heads
        self.head_dim = dim // heads
        self.scale = self.head_dim ** -0.5
        self.prefix_tokens = prefix_tokens
        self.qkv = LinearKMaskedBias(dim, 3 * dim)
        self.proj = nn.Linear(dim, dim)

    def forward(self, x: torch.Tensor, sin: torch.Tensor, cos: torch.Tensor) -> torch.Tensor:
        b, n, c = x.shape
        qkv = self.qkv(x).reshape(b, n, 3, self.heads, self.head_dim).permute(2, 0, 3, 1, 4)
        q, k, v = qkv[0], qkv[1], qkv[2]  # [B, heads, N, head_dim]
        p = self.prefix_tokens
        # RoPE on patch tokens only; CLS and storage tokens keep no position.
        q = torch.cat([q[:, :, :p], apply_rope(q[:, :, p:], sin, cos)], dim=2)
        k = torch.cat([k[:, :, :p], apply_rope(k[:, :, p:], sin, cos)], dim=2)
        attn = torch.softmax((q * self.scale) @ k.transpose(-2, -1), dim=-1)
        out = (attn @ v).transpose(1, 2).reshape(b, n, c)
        return self.proj(out)


class LayerScale(nn.Module):
    def __init__(self, dim: int):
        super().__init__()
        self.gamma = nn.Parameter(torch.full((dim,), 1e-5))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x * self.gamma


class Mlp(nn.Module):
    def __init__(self, dim: int, hidden: int):
        super().__init__()
        self.fc1 = nn.Linear(dim, hidden)
        self.fc2 = nn.Linear(hidden, dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.fc2(F.gelu(self.fc1(x)))  # exact (erf) GELU


class Block(nn.Module):
    def __init__(self, dim: int, heads: int, hidden: int, prefix_tokens: int):
        super().__init__()
        self.norm1 = nn.LayerNorm(dim, eps=LAYER_NORM_EPS)
        self.attn = Attention(dim, heads, prefix_tokens)
        self.ls1 = LayerScale(dim)
        self.norm2 = nn.LayerNorm(dim, eps=LAYER_NORM_EPS)
        self.mlp = Mlp(dim, hidden)
        self.ls2 = LayerScale(dim)

    def forward(self, x: torch.Tensor, sin: torch.Tensor, cos: torch.Tensor) -> torch.Tensor:
        x = x + self.ls1(self.attn(self.norm1(x), sin, cos))
        return x + self.ls2(self.mlp(self.norm2(x)))


class DinoVisionTransformer(nn.Module):
    def __init__(self, arch: str):
        super().__init__()
        dim, depth, heads, hidden = PRESETS[arch]
        self.arch = arch
        self.patch_size = PATCH_SIZE
        self.embed_dim = dim
        self.num_heads = heads
        self.depth = depth
        self.num_storage_tokens = STORAGE_TOKENS
        self.contract_version = CONTRACT_VERSION
        self.mean: List[float] = list(IMAGENET_MEAN)
        self.std: List[float] = list(IMAGENET_STD)
        self.cls_token = nn.Parameter(torch.zeros(1, 1, dim))
        self.storage_tokens = nn.Parameter(torch.zeros(1, STORAGE_TOKENS, dim))
        self.mask_token = nn.Parameter(torch.zeros(1, dim))
        self.patch_embed = PatchEmbed(dim)
        self.rope_embed = RopeEmbedding(dim // heads)
        self.blocks = nn.ModuleList(
            [Block(dim, heads, hidden, 1 + STORAGE_TOKENS) for _ in range(depth)])
        self.norm = nn.LayerNorm(dim, eps=LAYER_NORM_EPS)

    def forward_tokens(self, x: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
        """x: [B, 3, H, W] ImageNet-normalised -> (cls [B, C], patch map [B, C, H/16, W/16])."""
        patches = self.patch_embed(x)
        b, c, h, w = patches.shape
        tokens = patches.flatten(2).transpose(1, 2)  # row-major: token = i * w + j
        prefix = torch.cat([self.cls_token.expand(b, -1, -1),
                            self.storage_tokens.expand(b, -1, -1)], dim=1)
        x = torch.cat([prefix, tokens], dim=1)
        sin, cos = self.rope_embed(h, w)
        for block in self.blocks:
            x = block(x, sin, cos)
        x = self.norm(x)
        cls = x[:, 0]
        # Patch tokens only: the 4 storage tokens come right after CLS (the paper's code
        # slices [:, 1:][:, :h*w], which keeps them and drops the last 4 patches).
        start = 1 + self.num_storage_tokens
        patch_map = x[:, start:].reshape(b, h, w, c).permute(0, 3, 1, 2).contiguous()
        return cls, patch_map

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.forward_tokens(x)[1]


def random_init(model: DinoVisionTransformer, seed: int) -> None:
    torch.manual_seed(seed)
    with torch.no_grad():
        for name, param in model.named_parameters():
            if name.endswith("gamma"):
                # Upstream initialises LayerScale at 1e-5; random weights use 1 so that
                # every block (and hence LoRA) visibly changes the output.
                param.fill_(1.0)
            elif name.startswith("norm") or ".norm" in name:
                param.fill_(1.0 if name.endswith("weight") else 0.0)
            elif name.endswith("bias"):
                param.normal_(0.0, 0.02)
            else:
                nn.init.trunc_normal_(param, std=0.02)
        for block in model.blocks:
            dim = model.embed_dim
            mask = torch.ones(3 * dim)
            mask[dim:2 * dim] = 0.0
            block.attn.qkv.bias_mask.copy_(mask)


def check_bias_masks(model: DinoVisionTransformer) -> None:
    dim = model.embed_dim
    for index, block in enumerate(model.blocks):
        mask = block.attn.qkv.bias_mask
        if not bool(((mask == 0) | (mask == 1)).all()):
            bad = int((~((mask == 0) | (mask == 1))).sum())
            raise SystemExit(f"export_dinov3: blocks.{index}.attn.qkv.bias_mask holds {bad} values "
                             "that are not 0/1 (NaN means the checkpoint did not set it)")
        sums = [int(mask[i * dim:(i + 1) * dim].sum()) for i in range(3)]
        if index == 0:
            print(f"bias_mask sums (q, k, v) of block 0: {sums} (dim {dim})")
        if sums != [dim, 0, dim]:
            print(f"warning: blocks.{index}.attn.qkv.bias_mask sums {sums}, expected "
                  f"[{dim}, 0, {dim}]", file=sys.stderr)


# Keys that official checkpoints carry for training only and that inference never reads:
# the SAT-493M ViT-L keeps a separate norm for the local crops' CLS token
# (untie_global_and_local_cls_norm). Exactly these are dropped; any other key the
# architecture does not have still fails the strict load.
TRAINING_ONLY_PREFIXES = ("local_cls_norm.",)


def drop_training_only_keys(state: dict) -> dict:
    dropped = sorted(k for k in state if k.startswith(TRAINING_ONLY_PREFIXES))
    if dropped:
        print(f"export_dinov3: dropped {len(dropped)} training-only keys not used at inference: "
              f"{', '.join(dropped)}")
    return {k: v for k, v in state.items() if k not in dropped}


def arch_from_state_dict(state: dict) -> str:
    """The preset whose width, depth, head count and MLP width the weights have.

    The head count is read from the RoPE periods: there are head_dim / 4 of them."""
    for key in ("cls_token", "rope_embed.periods", "blocks.0.mlp.fc1.weight"):
        if key not in state:
            raise SystemExit(f"export_dinov3: the weights have no '{key}': not a DINOv3 ViT state_dict")
    dim = state["cls_token"].shape[-1]
    depth = len({k.split(".")[1] for k in state if k.startswith("blocks.")})
    head_dim = 4 * state["rope_embed.periods"].numel()
    heads = dim // head_dim if head_dim > 0 and dim % head_dim == 0 else 0
    hidden = state["blocks.0.mlp.fc1.weight"].shape[0]
    for name, preset in PRESETS.items():
        if preset == (dim, depth, heads, hidden):
            return name
    raise SystemExit(f"export_dinov3: no preset has embed_dim {dim}, depth {depth}, {heads} heads "
                     f"(head_dim {head_dim}) and MLP width {hidden}; presets: "
                     + ", ".join(f"{n} {p}" for n, p in PRESETS.items()))


def load_weights(path: str) -> Tuple[str, dict]:
    state = torch.load(path, map_location="cpu")
    if isinstance(state, dict) and "model" in state and "cls_token" not in state:
        state = state["model"]
    if not isinstance(state, dict):
        raise SystemExit(f"export_dinov3: '{path}' holds a {type(state).__name__}, expected a state_dict")
    state = drop_training_only_keys(state)
    return arch_from_state_dict(state), state


def max_parity_diff(eager: nn.Module, scripted: torch.jit.ScriptModule,
                    sizes: List[Tuple[int, int]], seed: int) -> float:
    generator = torch.Generator().manual_seed(seed + 1)
    worst = 0.0
    with torch.no_grad():
        for h, w in sizes:
            x = torch.randn(2, 3, h, w, generator=generator)
            cls_e, map_e = eager.forward_tokens(x)
            cls_s, map_s = scripted.forward_tokens(x)
            if map_s.shape != (2, eager.embed_dim, h // PATCH_SIZE, w // PATCH_SIZE):
                raise SystemExit(f"export_dinov3: scripted map has shape {tuple(map_s.shape)} at {h}x{w}")
            diff = max(float((cls_e - cls_s).abs().max()), float((map_e - map_s).abs().max()))
            print(f"scripted vs eager at {h}x{w}: max abs diff {diff:.3e}")
            worst = max(worst, diff)
    return worst


def main(args: argparse.Namespace) -> int:
    torch.set_num_threads(max(1, min(4, torch.get_num_threads())))
    if args.weights:
        arch, state = load_weights(args.weights)
        if args.preset and args.preset != arch:
            raise SystemExit(f"export_dinov3: --preset {args.preset} but the weights are {arch}")
        model = DinoVisionTransformer(arch)
        try:
            model.load_state_dict(state, strict=True)
        except RuntimeError as error:
            raise SystemExit(f"export_dinov3: '{args.weights}' does not fit the {arch} "
                             f"architecture: {error}")
        model.rope_embed.periods.copy_(state["rope_embed.periods"].float())
    else:
        arch = args.preset
        model = DinoVisionTransformer(arch)
        random_init(model, args.seed)
    model.eval()
    check_bias_masks(model)
    periods = ", ".join(f"{v:g}" for v in model.rope_embed.periods.tolist())
    print(f"arch {arch}: embed_dim {model.embed_dim}, depth {model.depth}, heads {model.num_heads}, "
          f"{sum(p.numel() for p in model.parameters()):,} parameters; RoPE periods [{periods}]")

    scripted = torch.jit.script(model)
    worst = max_parity_diff(model, scripted, args.check_sizes, args.seed)
    print(f"max abs diff scripted vs eager: {worst:.3e}")
    if not worst < args.tolerance:
        print(f"export_dinov3: scripted and eager differ by {worst:.3e} > {args.tolerance:g}",
              file=sys.stderr)
        return 1

    output = os.path.abspath(args.output)
    os.makedirs(os.path.dirname(output), exist_ok=True)
    temp = f"{output}.tmp{os.getpid()}"
    try:
        torch.jit.save(scripted, temp)
        os.replace(temp, output)  # readers see the old file or the complete new one
    finally:
        if os.path.exists(temp):
            os.remove(temp)
    print(f"wrote {output}")
    return 0


if __name__ == "__main__":
    sys.exit(main(ARGS))

#!/usr/bin/python3
"""Writes a TorchScript module with wiser-mini's text interface, for tests of the frozen-encoder
variant of the chunk policy: `encode_text(List[str]) -> [N, 16]`, unit rows, a fixed function of
the characters. It stands in for the interface only; it knows nothing.

usage: stand_in_text_encoder.py OUT.pt
"""
import sys
from typing import List

import torch


class StandIn(torch.nn.Module):
    def __init__(self):
        super().__init__()
        generator = torch.Generator().manual_seed(0)
        self.table = torch.nn.Parameter(torch.randn(97, 16, generator=generator))

    @torch.jit.export
    def encode_text(self, texts: List[str]) -> torch.Tensor:
        rows = []
        for text in texts:
            v = torch.zeros(16)
            for c in text:
                v = v + self.table[ord(c) % 97]
            rows.append(v / (v.norm() + 1e-6))
        return torch.stack(rows)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x


if __name__ == "__main__":
    torch.jit.script(StandIn()).save(sys.argv[1])

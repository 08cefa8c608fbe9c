"""The two instruction encoders' inputs: word ids for the scratch encoder, frozen features for mini.

scratch: a word vocabulary built from the training instructions; the embeddings and transformer
         that read the ids are part of the policy and trained with it (model.ScratchTextEncoder).
mini:    wiser-mini's text tower, frozen: a TorchScript module (mini/weights/wiser-mini.pt)
         whose `encode_text(List[str]) -> [N, 196]` gives unit-length embeddings. wiser-mini's
         space is made for sub-task prompts, so the instruction is decomposed as GWM-MPC does it
         ("Pick up the {X} from the table", "Place the grasped object to the {Y} on the table")
         and the two embeddings are concatenated (2 x 196 numbers); an instruction outside that
         template is embedded whole, in both halves. The policy learns only a projection of them
         (model.FrozenFeatureEncoder).

`TextInputs` turns a list of instructions into the tensor the policy's text encoder takes; frozen
features are cached per distinct instruction (the frozen encoder runs once per instruction).
"""
import logging
import os
import re

import torch

from mini.provenance import sha256_file
from model import Vocabulary


# The instruction template, as policies/builtin/gwm_mpc_policy.cc's DecomposeInstruction reads it.
_INSTRUCTION = re.compile(r"^Pick up (?:the )?(.+) and place it onto (?:the )?(.+?)\.?$")


def sub_task_prompts(instruction):
    """(pick prompt, place prompt) of an instruction; (instruction, instruction) with a warning if
    it does not follow the template 'Pick up the {X} and place it onto the {Y}.'."""
    m = _INSTRUCTION.match(instruction)
    if not m:
        logging.getLogger("chunk_policy").warning(
            "instruction %r does not follow the template 'Pick up the {X} and place it onto the "
            "{Y}.'; embedding it whole", instruction)
        return instruction, instruction
    return (f"Pick up the {m.group(1)} from the table",
            f"Place the grasped object to the {m.group(2)} on the table")


REPOSITORY = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..",
                                          "..", ".."))


class MiniTextEncoder:
    """wiser-mini's frozen text encoder, loaded from its TorchScript file (a relative path is taken
    from the repository root, so the configuration works from any directory)."""

    def __init__(self, path):
        path = os.path.join(REPOSITORY, path)  # an absolute path stays as it is
        if not os.path.exists(path):
            raise ValueError(f"mini.model: {path} does not exist; wiser-mini's weights are "
                             "mini/weights/wiser-mini.pt (see mini/README.md)")
        module = torch.jit.load(path, map_location="cpu")
        if not hasattr(module, "encode_text"):
            raise ValueError(f"mini.model: {path} has no encode_text method; expected wiser-mini's "
                             "TorchScript export")
        self.module = module.float().eval()
        self.path = path
        self.sha256 = sha256_file(path)
        probe = "Pick up the red cube and place it onto the flag of France."
        self.dim = int(self([probe]).shape[1])

    def __call__(self, texts):
        """Instructions -> (N, 2 x D): the pick and the place prompt's embeddings side by side."""
        prompts = [p for text in texts for p in sub_task_prompts(text)]
        with torch.no_grad():
            embedded = self.module.encode_text(prompts).float()
        return embedded.reshape(len(texts), -1)


class TextInputs:
    """Instructions -> the text tensor of the policy: (N, L) word ids, or (N, D) frozen features."""

    def __init__(self, kind, max_tokens, vocab=None, mini=None):
        self.kind, self.max_tokens, self.vocab, self.mini = kind, max_tokens, vocab, mini
        self._cache = {}

    @classmethod
    def for_training(cls, config, instructions):
        m = config["model"]
        if m["text_encoder"] == "scratch":
            return cls("scratch", m["max_tokens"], vocab=Vocabulary.build(instructions))
        return cls("mini", m["max_tokens"], mini=MiniTextEncoder(config["mini"]["model"]))

    def feature_dim(self):
        return None if self.mini is None else self.mini.dim

    def __call__(self, texts):
        if self.kind == "scratch":
            return self.vocab.encode(texts, self.max_tokens)
        missing = [t for t in dict.fromkeys(texts) if t not in self._cache]
        if missing:
            for text, row in zip(missing, self.mini(missing)):
                self._cache[text] = row
        return torch.stack([self._cache[t] for t in texts])

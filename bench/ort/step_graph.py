"""One tick of a HydraPolicy as a traceable module for ONNX export.

Inputs, in order: each camera's raw uint8 frame [H, W, 3] (native size; the
crop, channel order and scale happen inside the graph, as in a hydra-rt tick),
each low-dim input float [dim], then LSTM state lstm_h, lstm_c [layers, 1, hidden].
Outputs: the policy outputs present (batch 1), then lstm_h_out, lstm_c_out.
The LSTM is written as one Gemm per layer on concat(input, h) plus elementwise
cell ops, so that a quantizer can treat it like any other Gemm."""
import torch
import torch.nn as nn
import torch.nn.functional as F

from exporter.reference import OUTPUTS
from models.policy import HydraPolicy, preprocess_frames

STATE_INPUTS = ("lstm_h", "lstm_c")
STATE_OUTPUTS = ("lstm_h_out", "lstm_c_out")


class StepGraph(nn.Module):
    def __init__(self, policy: HydraPolicy):
        super().__init__()
        self.policy = policy
        cfg = policy.cfg
        self.input_names = [c.name for c in cfg.cameras] + [d.name for d in cfg.low_dim]
        for l in range(cfg.lstm_layers):
            lstm = policy.lstm
            w = torch.cat([getattr(lstm, f"weight_ih_l{l}"), getattr(lstm, f"weight_hh_l{l}")], 1)
            b = getattr(lstm, f"bias_ih_l{l}") + getattr(lstm, f"bias_hh_l{l}")
            self.register_buffer(f"lstm_w{l}", w.detach().clone())
            self.register_buffer(f"lstm_b{l}", b.detach().clone())
        with torch.no_grad():
            self.output_names = [k for k in OUTPUTS if k in self._outputs(*self.example())]
        self.eval()

    def example(self):
        """Zero inputs of the right shapes and dtypes."""
        cfg = self.policy.cfg
        frames = [torch.zeros(c.height, c.width, 3, dtype=torch.uint8) for c in cfg.cameras]
        low = [torch.zeros(d.dim) for d in cfg.low_dim]
        state = torch.zeros(cfg.lstm_layers, 1, cfg.lstm_hidden)
        return (*frames, *low, state, state.clone())

    def _features(self, frames, low):
        """x_t [1, input_dim]; a shared trunk runs every camera in one batch."""
        cfg = self.policy.cfg
        crops = [preprocess_frames(f[None], cam, cfg.image_scale, False, False)
                 for f, cam in zip(frames, cfg.cameras)]
        if cfg.shared_trunk and crops:
            cams = self.policy.encoders[0](torch.cat(crops)).split(1)
        else:
            cams = [enc(x) for enc, x in zip(self.policy.encoders, crops)]
        feats = {cam.name: z for cam, z in zip(cfg.cameras, cams)}
        feats.update({d.name: v.float()[None] for d, v in zip(cfg.low_dim, low)})
        return torch.cat([feats[n] for n in cfg.feature_order], dim=1)

    def _outputs(self, *inputs):
        cfg = self.policy.cfg
        n_cam = len(cfg.cameras)
        frames, low = inputs[:n_cam], inputs[n_cam:len(self.input_names)]
        h, c = inputs[-2], inputs[-1]
        x = self._features(frames, low)
        layer_in, hs, cs = x, [], []
        for l in range(cfg.lstm_layers):
            gates = F.linear(torch.cat([layer_in, h[l]], 1), getattr(self, f"lstm_w{l}"),
                             getattr(self, f"lstm_b{l}"))
            i, f, g, o = gates.chunk(4, 1)  # PyTorch's gate order
            c_new = torch.sigmoid(f) * c[l] + torch.sigmoid(i) * torch.tanh(g)
            layer_in = torch.sigmoid(o) * torch.tanh(c_new)
            hs.append(layer_in)
            cs.append(c_new)
        out = self.policy.heads(layer_in, x)
        out["lstm_h_out"], out["lstm_c_out"] = torch.stack(hs), torch.stack(cs)
        return out

    def forward(self, *inputs):
        out = self._outputs(*inputs)
        return tuple(out[k] for k in self.output_names + list(STATE_OUTPUTS))

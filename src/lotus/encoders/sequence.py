"""Token-sequence task encoders over the prefix token sequence: LSTM / GRU (LTL2Action's
sequence baselines, Kuo et al.'s LSTM) and a Transformer encoder (T2TL, Zhang et al., 2023)."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import torch
from torch import Tensor, nn
from torch.nn.utils.rnn import pack_padded_sequence

from lotus.encoders.attention import sinusoid
from lotus.encoders.base import TaskEncoder, TokenInputs, check_choice, check_positive
from lotus.ltl.vocabulary import PAD_ID, Vocabulary


class RecurrentEncoder(TaskEncoder):
    """Embedding -> ``num_layers`` bidirectional LSTM/GRU; the output is the last layer's final
    forward and backward states concatenated (``output_dim = 2 * hidden_dim``).

    Defaults as LTL2Action: embedding 32, 2 layers, hidden 16 per direction -> 32.
    """

    input_kind = "tokens"
    cell: str = "lstm"

    def __init__(self, vocab: Vocabulary, *, embedding_dim: int = 32, hidden_dim: int = 16,
                 num_layers: int = 2, bidirectional: bool = True) -> None:
        check_positive(embedding_dim=embedding_dim, hidden_dim=hidden_dim, num_layers=num_layers)
        check_choice("bidirectional", bidirectional, (True, False))
        directions = 2 if bidirectional else 1
        super().__init__(vocab, directions * hidden_dim)
        self.embed = nn.Embedding(len(vocab), embedding_dim, padding_idx=PAD_ID)
        rnn = nn.LSTM if self.cell == "lstm" else nn.GRU
        self.rnn = rnn(embedding_dim, hidden_dim, num_layers, batch_first=True,
                       bidirectional=bidirectional)
        self.directions = directions

    def forward(self, inputs: TokenInputs) -> Tensor:
        if self.cell == "lstm" and inputs.tokens.device.type == "cpu":
            return self._dense_lstm(inputs)
        # Packing makes the backward direction start at each sequence's last real token.
        packed = pack_padded_sequence(self.embed(inputs.tokens), inputs.lengths.cpu(),
                                      batch_first=True, enforce_sorted=False)
        final = self.rnn(packed)[1]
        last = final[-self.directions:]  # the last layer's directions, [dirs, D, hidden]
        return last.transpose(0, 1).reshape(last.shape[1], -1)

    def _dense_lstm(self, inputs: TokenInputs) -> Tensor:
        """What ``self.rnn`` computes on a packed batch, layer by layer and direction by direction
        on dense, time-major tensors. The backward direction reads each sequence reversed in
        place, so it too starts at the last real token, and the right padding comes after.

        Why: on the CPU a dense LSTM takes oneDNN's fused kernels, while a packed batch runs one
        autograd step per time step, ~3x slower in forward + backward on PPO minibatches. The
        GRU has no such kernel in PyTorch, and padding only adds work to it, so it stays packed,
        as does a CUDA LSTM (cuDNN runs packed batches natively).
        """
        x = self.embed(inputs.tokens).transpose(0, 1)  # [L, D, E]
        steps, batch = x.shape[:2]
        lengths = inputs.lengths.to(x.device)
        time = torch.arange(steps, device=x.device)[:, None]
        column = torch.arange(batch, device=x.device)
        source = torch.where(time < lengths, lengths - 1 - time, time)  # reversal, [L, D]
        reverse = (source * batch + column).reshape(-1)
        last = (lengths - 1) * batch + column

        def flip(t: Tensor) -> Tensor:  # its own inverse: it also lines outputs up again
            return _rows(t, reverse).view(steps, batch, -1)

        for layer in range(self.rnn.num_layers):
            outputs = [self._lstm_layer(x, f"l{layer}")]
            if self.directions == 2:
                outputs.append(self._lstm_layer(flip(x), f"l{layer}_reverse"))
                x = torch.cat([outputs[0], flip(outputs[1])], 2)
            else:
                x = outputs[0]
        # Each direction's final state is its output after its last real step.
        return torch.cat([_rows(y, last) for y in outputs], 1)

    def _lstm_layer(self, x: Tensor, name: str) -> Tensor:
        """One direction of one layer, with ``self.rnn``'s parameters for it (``name``:
        ``l0``, ``l0_reverse``, ...), so checkpoints of either path load in the other."""
        params = [getattr(self.rnn, f"{kind}_{name}")
                  for kind in ("weight_ih", "weight_hh", "bias_ih", "bias_hh")]
        h0 = x.new_zeros(1, x.shape[1], self.rnn.hidden_size)
        return torch.lstm(x, (h0, h0), params, True, 1, 0.0, self.training, False, False)[0]


def _rows(x: Tensor, index: Tensor) -> Tensor:
    """Rows ``index`` of a time-major ``x`` [L, D, F] read as L*D rows of F: [len(index), F]."""
    return x.reshape(-1, x.shape[-1]).index_select(0, index)


class LSTMEncoder(RecurrentEncoder):
    cell = "lstm"


class GRUEncoder(RecurrentEncoder):
    cell = "gru"


class TransformerEncoder(TaskEncoder):
    """T2TL's LTL encoder: embedding + sinusoidal positions, ``num_layers`` post-LN Transformer
    encoder layers, mean over the non-padding tokens, linear to ``output_dim``.

    Defaults as T2TL: d_model 64, 8 heads, 4 layers, feed-forward 256, output 16. Dropout 0: an
    RL encoder whose output is a policy input should be deterministic given its parameters.
    ``bucketed``: encode sequences of similar length together (``length_buckets``), the same
    function with less padding.
    """

    input_kind = "tokens"

    def __init__(self, vocab: Vocabulary, *, d_model: int = 64, heads: int = 8,
                 num_layers: int = 4, ff_dim: int = 256, output_dim: int = 16,
                 dropout: float = 0.0, bucketed: bool = True) -> None:
        check_positive(d_model=d_model, heads=heads, num_layers=num_layers, ff_dim=ff_dim,
                       output_dim=output_dim)
        if d_model % heads:
            raise ValueError(f"heads: {heads} does not divide d_model {d_model}")
        if not 0.0 <= dropout < 1.0:
            raise ValueError(f"dropout: expected a value in [0, 1), got {dropout!r}")
        check_choice("bucketed", bucketed, (True, False))
        super().__init__(vocab, output_dim)
        self.embed = nn.Embedding(len(vocab), d_model, padding_idx=PAD_ID)
        layer = nn.TransformerEncoderLayer(d_model, heads, ff_dim, dropout, batch_first=True)
        # Nested tensors would give the inference path different kernels than the training path.
        self.encoder = nn.TransformerEncoder(layer, num_layers, enable_nested_tensor=False)
        self.out = nn.Linear(d_model, output_dim)
        self.bucketed = bucketed

    def forward(self, inputs: TokenInputs) -> Tensor:
        groups = length_buckets(inputs.lengths.tolist()) if self.bucketed else None
        if groups is None:
            return self._encode(inputs.tokens)
        # Each bucket is cut to its own longest sequence: the padding the others would add costs
        # every layer's feed-forward and attention, and the masked result is the same.
        order = torch.as_tensor([r for rows, _ in groups for r in rows])
        inverse = torch.empty_like(order)
        inverse[order] = torch.arange(order.numel())
        device = inputs.tokens.device
        tokens = inputs.tokens.index_select(0, order.to(device))
        parts = [self._encode(chunk[:, :length]) for chunk, (_, length)
                 in zip(tokens.split([len(rows) for rows, _ in groups]), groups, strict=True)]
        return torch.cat(parts).index_select(0, inverse.to(device))

    def _encode(self, tokens: Tensor) -> Tensor:
        x = self.embed(tokens)
        x = x + sinusoid(tokens.shape[1], x.shape[2], x)
        pad = tokens == PAD_ID
        h = self.encoder(x, src_key_padding_mask=pad)
        keep = (~pad).unsqueeze(-1).to(h.dtype)
        pooled = (h * keep).sum(1) / keep.sum(1).clamp_min(1.0)
        return self.out(pooled)


# The fixed cost of one bucket (one more pass through the layers), in padded tokens. Of 8, 24, 64
# and 160, 64 was the fastest on PPO minibatches of both LetterWorld families (one CPU thread,
# forward + backward, 85 ms against 195 ms unbucketed; docs/benchmarks.md).
BUCKET_COST = 64


def length_buckets(lengths: Sequence[int], bucket_cost: int | None = None
                   ) -> list[tuple[list[int], int]] | None:
    """Rows grouped into buckets of similar length, each with its longest length, chosen to
    minimise the padded tokens plus ``bucket_cost`` per bucket (an exact dynamic programme over
    the distinct lengths: in an optimal split each bucket is a range of them). None when one
    bucket is best."""
    rows_of = Counter(lengths)
    if len(rows_of) < 2:
        return None
    bucket_cost = BUCKET_COST if bucket_cost is None else bucket_cost
    distinct = sorted(rows_of)
    count = [rows_of[n] for n in distinct]
    # best[j]: the cost of the rows with the j shortest distinct lengths; cut[j]: its last bucket
    best, cut = [0.0] + [float("inf")] * len(distinct), [0] * (len(distinct) + 1)
    for j in range(1, len(distinct) + 1):
        rows = 0
        for i in range(j, 0, -1):  # last bucket = distinct lengths i-1 .. j-1, padded to j-1
            rows += count[i - 1]
            cost = best[i - 1] + rows * distinct[j - 1] + bucket_cost
            if cost < best[j]:
                best[j], cut[j] = cost, i - 1
    bounds, j = [], len(distinct)
    while j > 0:
        bounds.append((cut[j], j))
        j = cut[j]
    if len(bounds) == 1:
        return None
    bucket_of = {}
    for b, (i, j) in enumerate(bounds):
        for k in range(i, j):
            bucket_of[distinct[k]] = b
    groups: list[list[int]] = [[] for _ in bounds]
    for row, n in enumerate(lengths):
        groups[bucket_of[n]].append(row)
    return [(rows, distinct[j - 1]) for rows, (_, j) in zip(groups, bounds, strict=True)]

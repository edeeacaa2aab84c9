"""Token-sequence task encoders over the prefix token sequence: LSTM / GRU (LTL2Action's
sequence baselines, Kuo et al.'s LSTM) and a Transformer encoder (T2TL, Zhang et al., 2023)."""

from __future__ import annotations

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
        # Packing makes the backward direction start at each sequence's last real token.
        packed = pack_padded_sequence(self.embed(inputs.tokens), inputs.lengths.cpu(),
                                      batch_first=True, enforce_sorted=False)
        _, state = self.rnn(packed)
        final = state[0] if isinstance(state, tuple) else state  # LSTM: (h, c)
        last = final[-self.directions:]  # the last layer's directions, [dirs, D, hidden]
        return last.transpose(0, 1).reshape(last.shape[1], -1)


class LSTMEncoder(RecurrentEncoder):
    cell = "lstm"


class GRUEncoder(RecurrentEncoder):
    cell = "gru"


class TransformerEncoder(TaskEncoder):
    """T2TL's LTL encoder: embedding + sinusoidal positions, ``num_layers`` post-LN Transformer
    encoder layers, mean over the non-padding tokens, linear to ``output_dim``.

    Defaults as T2TL: d_model 64, 8 heads, 4 layers, feed-forward 256, output 16. Dropout 0: an
    RL encoder whose output is a policy input should be deterministic given its parameters.
    """

    input_kind = "tokens"

    def __init__(self, vocab: Vocabulary, *, d_model: int = 64, heads: int = 8,
                 num_layers: int = 4, ff_dim: int = 256, output_dim: int = 16,
                 dropout: float = 0.0) -> None:
        check_positive(d_model=d_model, heads=heads, num_layers=num_layers, ff_dim=ff_dim,
                       output_dim=output_dim)
        if d_model % heads:
            raise ValueError(f"heads: {heads} does not divide d_model {d_model}")
        if not 0.0 <= dropout < 1.0:
            raise ValueError(f"dropout: expected a value in [0, 1), got {dropout!r}")
        super().__init__(vocab, output_dim)
        self.embed = nn.Embedding(len(vocab), d_model, padding_idx=PAD_ID)
        layer = nn.TransformerEncoderLayer(d_model, heads, ff_dim, dropout, batch_first=True)
        # Nested tensors would give the inference path different kernels than the training path.
        self.encoder = nn.TransformerEncoder(layer, num_layers, enable_nested_tensor=False)
        self.out = nn.Linear(d_model, output_dim)

    def forward(self, inputs: TokenInputs) -> Tensor:
        tokens = inputs.tokens
        x = self.embed(tokens)
        x = x + sinusoid(tokens.shape[1], x.shape[2], x)
        pad = tokens == PAD_ID
        h = self.encoder(x, src_key_padding_mask=pad)
        keep = (~pad).unsqueeze(-1).to(h.dtype)
        pooled = (h * keep).sum(1) / keep.sum(1).clamp_min(1.0)
        return self.out(pooled)

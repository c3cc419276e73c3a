"""Our networks in PyTorch, both ways (python3-torch is optional).

    import slgp, slgp.torch_models as tm
    models = slgp.Models.bundled()
    wm = tm.from_slgp(models.world_model)      # a torch module with our weights
    ...train it in torch...
    tm.to_slgp(wm, models.world_model)         # plan with the torch weights

Each module is built from the network's config (network.config()) with the
layers in our order — nn.Sequential of [Linear, LayerNorm, ReLU, Dropout?] per
hidden layer, then Linear — so its state_dict names are the names of
network.state_dict(): "decoder.0.weight", "decoder.1.weight" (LayerNorm),
..., plus the normalisers "state_norm.mean", "state_norm.std" (and the world
model's "delta_norm.*"). Inputs are batches (n, features), as in slgp.

Models that read the absolute state (every per-map model) normalise it here
as in C++; map-general models read egocentric features (ray distances on
the map), computed by slgp: pass state_input=network.state_input(states).
"""

import torch
from torch import nn

__all__ = ["WorldModel", "SafetyClassifier", "ActionDecoder", "from_slgp", "to_slgp", "mlp"]


def mlp(config):
    """The nn.Sequential of one of our MLP configs ({input, hidden, output, hidden_layers, layer_norm, dropout})."""
    layers, width = [], int(config["input"])
    for _ in range(int(config["hidden_layers"])):
        layers.append(nn.Linear(width, int(config["hidden"])))
        if config.get("layer_norm", True):
            layers.append(nn.LayerNorm(int(config["hidden"]), eps=1e-5))
        layers.append(nn.ReLU())
        if float(config.get("dropout", 0.0)) > 0:
            layers.append(nn.Dropout(float(config["dropout"])))
        width = int(config["hidden"])
    layers.append(nn.Linear(width, int(config["output"])))
    return nn.Sequential(*layers)


class Normalizer(nn.Module):
    """(x - mean) / std with the statistics of the training data, as buffers."""

    def __init__(self, dim):
        super().__init__()
        self.register_buffer("mean", torch.zeros(dim))
        self.register_buffer("std", torch.ones(dim))

    def forward(self, x):
        return (x - self.mean) / self.std


def _absolute(features):
    return features is None or features.get("kind", "absolute") == "absolute"


class _StateInput(nn.Module):
    def _input(self, states, state_input):
        if state_input is not None:
            return state_input
        if not self.absolute:
            raise ValueError("this network reads egocentric features of the map: pass "
                             "state_input=network.state_input(states) (computed by slgp)")
        return self.state_norm(states)


class WorldModel(_StateInput):
    """The latent action VAE: encode(s, s') → z (the posterior mean), predict(s, z) → s'."""

    def __init__(self, config):
        super().__init__()
        nets = config["networks"]
        self.latent = int(config["world_model"]["latent"])
        self.absolute = _absolute(config["world_model"].get("features"))
        self.encoder = mlp(nets["encoder"])
        self.decoder = mlp(nets["decoder"])
        self.state_norm = Normalizer(int(nets["decoder"]["input"]) - self.latent)
        self.delta_norm = Normalizer(4)

    def predict(self, states, latents, state_input=None):
        x = self._input(states, state_input)
        delta = self.decoder(torch.cat([x, latents], dim=-1))
        return states + delta * self.delta_norm.std + self.delta_norm.mean

    def encode(self, states, next_states, state_input=None):
        x = self._input(states, state_input)
        out = self.encoder(torch.cat([x, self.delta_norm(next_states - states)], dim=-1))
        return out[..., : self.latent]

    def forward(self, states, latents, state_input=None):
        return self.predict(states, latents, state_input)


class _StateLatentNetwork(_StateInput):
    def __init__(self, config):
        super().__init__()
        self.latent = int(config["network"]["latent"])
        self.absolute = _absolute(config["network"].get("features"))
        self.net = mlp(config["networks"]["net"])
        self.state_norm = Normalizer(int(config["networks"]["net"]["input"]) - self.latent)

    def logits(self, states, latents, state_input=None):
        return self.net(torch.cat([self._input(states, state_input), latents], dim=-1))


class SafetyClassifier(_StateLatentNetwork):
    """c(s, z) = σ(MLP([s; z])): the probability (n,) that the step is safe."""

    def forward(self, states, latents, state_input=None):
        return torch.sigmoid(self.logits(states, latents, state_input)).squeeze(-1)


class ActionDecoder(_StateLatentNetwork):
    """a = clip(π(s, z), -1, 1): the action (n, 2) that executes a latent action."""

    def forward(self, states, latents, state_input=None):
        return torch.clamp(self.logits(states, latents, state_input), -1.0, 1.0)


_KINDS = {
    "world model": WorldModel,
    "dropout world model": WorldModel,
    "safety classifier": SafetyClassifier,
    "action decoder": ActionDecoder,
}


def from_slgp(network):
    """A torch module shaped as `network` (an slgp.Network) with its weights, in eval mode."""
    module = _KINDS[network.name](network.config())
    state = {k: torch.from_numpy(v.copy()) for k, v in network.state_dict().items()}
    module.load_state_dict(state, strict=True)
    return module.eval()


def to_slgp(module, network):
    """Loads a torch module's weights into `network` (its Models then plan with them)."""
    network.load_state_dict({k: v.detach().cpu().float().numpy() for k, v in module.state_dict().items()})

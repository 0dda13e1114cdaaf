"""How every benchmark names things: the controllers' labels, colours and column order,
and the RL card's image files."""

from __future__ import annotations

# How every benchmark names and colours a controller.
CONTROLLER_LABELS = {
    "fic": "FIC",
    "ic": "IC",
    "ic_critical": "IC critical",
    "osc": "OSC matched",
    "osc_robosuite": "OSC robosuite",
    "vic_tank": "VIC tank",
}
# The controllers every part of the main job compares, in its tables' column order.
MAIN_JOB_CONTROLLERS = tuple(CONTROLLER_LABELS)


PASSIVITY_LABELS = {"tdpa": "TDPA", "tdpa_er": "TDPA-ER"}


def controller_label(name: str) -> str:
    """A controller's label, and a passivity variant's ("ic+tdpa" -> "IC + TDPA",
    "ic+tdpa_er" -> "IC + TDPA-ER"); other names as they are."""
    base, separator, passivity = name.partition("+")
    label = CONTROLLER_LABELS.get(base, base)
    return f"{label} + {PASSIVITY_LABELS.get(passivity, passivity)}" if separator else label


CONTROLLER_COLOURS = {
    "fic": "tab:blue",
    "ic": "tab:orange",
    "ic_critical": "tab:purple",
    "osc": "tab:green",
    "osc_robosuite": "tab:olive",
    "vic_tank": "tab:red",
}


def rl_card_image(env_id: str) -> str:
    """The file name of ``env_id``'s learning curve on the RL card (``benchmarks.rl_card``)."""
    return f"rl_card_{env_id.split('/')[-1].split('-')[0].lower()}.png"

"""Sub-commands of the Monte Carlo evaluation: ``montecarlo``, ``report``, ``reproduce``."""


def add_commands(sub, add_config_options) -> None:
    """Register the evaluation sub-commands on the ``sonarnav`` sub-parser ``sub``."""

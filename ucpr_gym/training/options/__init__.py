"""What an agent config can switch on beyond its algorithm's hyperparameters (SB3, the
``train`` extra): an asymmetric critic that reads the episode's draw
(``asymmetric_critic``: :mod:`.asymmetric_policy`, :mod:`.privileged_vec`), a 1-D convolution
over the observation history (``features_extractor_class: history_conv1d``:
:mod:`.history_encoder`) and a randomisation curriculum (``randomization_curriculum``:
:mod:`.curriculum`). :func:`ucpr_gym.training.sb3.run.train` applies them."""

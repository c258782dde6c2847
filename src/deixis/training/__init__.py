"""Training and data-set tools, apart from the run-time code: the landmark gesture classifier
(:mod:`deixis.training.landmarks`, with the edited hand shapes of
:mod:`deixis.training.hand_edits` and its torch MLP trainer :mod:`deixis.training.mlp`), the gesture CNN (:mod:`deixis.training.cnn`) and its crop
data sets (:mod:`deixis.training.crops`). ``deixis train-gesture`` runs them."""

"""Studies built on the libraries for the main job and its report: the elastic attachment fit to
Figure 12 (``attachment_fit``), the free-free convergence study against the full FE model
(``truth``), and the thesis's control results beside ours (``thesis_control``)."""

"""Views: the matplotlib figures (the paper's, in ``paper_figures``; a
user's task, in ``task_figures``; what they share, in ``drawing``) and the
animated 3D page (``html``: :func:`~reachrl.views.html.view`,
:func:`~reachrl.views.html.save_view`).

Nothing is imported here, so neither matplotlib nor plotly loads before a
figure or a page is asked for.
"""

"""HTML reports: the page (``html``) and the sections of the demos' ``index.html``
(``demo``, ``trial_demo``)."""

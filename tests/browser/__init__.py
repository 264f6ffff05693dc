"""Browser-test harness: a throw-away JupyterLab server and a Playwright driver for Debian's Chromium.

``server``   starts ``jupyter lab`` from the project's environment on a free localhost port, with a token and
             temporary settings, workspace and runtime folders, in a temporary copy of the course.
``chromium`` finds Debian's ``/usr/bin/chromium`` and launches it through Playwright (never a downloaded browser).
``lab``      drives one JupyterLab page: open a notebook, Run ▸ Run All Cells, wait for the kernel, read outputs,
             move ipywidgets sliders, compare figure images, check the 3D animation, collect console errors.
"""

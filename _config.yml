# Jupyter Book 1 configuration of the chasebook book.
# Build: `make book` (= jupyter-book build . --all -W -n --keep-going). Sources live in book/;
# this file and _toc.yml sit at the top of the repository, so the HTML pages are
# _build/html/book/<chapter>.html and _build/html/index.html redirects to the root page.
title: "Chasing in a continuous world"
author: "chasebook developers"
copyright: "2026"
logo: ""
# Only the files listed in _toc.yml are pages; everything else in the repository
# (README, package, tests, virtualenv) is pruned before Sphinx even looks at it.
only_build_toc_files: true
exclude_patterns:
  - .venv
  - .git
  - .ci
  - .pytest_cache
  - .hypothesis
  - "**/.ipynb_checkpoints"
  - _build
  - book/_nbval
  - chasebook
  - tests
  - tools
  - results
  - artifacts-tmp
  - "*.egg-info"
  - README.md

#######################################################################################
# Execution: every chapter is run at build time; outputs are cached by jupyter-cache in
# _build/.jupyter_cache (keyed on the code cells, so prose edits do not re-execute).
execute:
  execute_notebooks: cache
  cache: ""               # empty = _build/.jupyter_cache
  timeout: 900            # seconds per cell (training runs are the slow ones)
  run_in_temp: false      # cwd = the notebook's folder (book/)
  allow_errors: false     # an exception in a cell is an error ...
  raise_on_error: true    # ... that stops the build, strict or not
  show_tb: true           # and its traceback is printed in the build log
  stderr_output: show
  exclude_patterns: []

#######################################################################################
parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - deflist
    - dollarmath
    - substitution
  myst_dmath_double_inline: true
  myst_url_schemes: [mailto, http, https]

#######################################################################################
html:
  favicon: book/_static/favicon.svg   # the browser asks for one; without it, a 404
  baseurl: ""
  use_multitoc_numbering: true
  comments:
    hypothesis: false
    utterances: false
# The theme's options (buttons, launch buttons, repository) are set in full below, in
# sphinx.config.html_theme_options, which replaces what Jupyter Book would derive from
# html:, launch_buttons: and repository: here.

#######################################################################################
sphinx:
  local_extensions:
    chasebook_book: tools/sphinxext   # see its docstring
  config:
    # Jupyter Book's default extensions, plus ours, minus sphinx_thebe: Thebe needs Binder
    # (unreachable), and sphinx-thebe 0.3.1 puts its `const THEBE_JS_URL` script on each
    # page twice, a console error ("Identifier 'THEBE_JS_URL' has already been declared").
    extensions:
      - sphinx_togglebutton
      - sphinx_copybutton
      - myst_nb
      - jupyter_book
      - sphinx_comments
      - sphinx_external_toc
      - sphinx.ext.intersphinx
      - sphinx_design
      - sphinx_book_theme
      - sphinx_exercise
      - sphinxcontrib.bibtex
      - chasebook_book
    html_theme_options:
      search_bar_text: "Search this book..."
      # pydata-sphinx-theme 0.17 adds a header bar with a second search field unless
      # this is set (sphinx-book-theme 1.3 already has one in its sidebar)
      navbar_persistent: []
      home_page_in_toc: true
      use_download_button: true     # .md, .ipynb (see tools/sphinxext) and .pdf (print)
      use_fullscreen_button: true
      use_repository_button: false
      use_edit_page_button: false
      use_issues_button: false
      use_source_button: false
      repository_url: ""
      repository_branch: main
      path_to_docs: ""
      # no launch buttons: Binder, JupyterHub, Colab, Deepnote and Thebe are unreachable
      # for this book's readers
      launch_buttons: {}
      extra_footer: ""
      announcement: ""
      analytics: {}
    # the theme's light/dark/auto switch starts in light mode (pydata-sphinx-theme reads
    # this from the template context; without it the console reports an invalid mode)
    html_context:
      default_mode: light
    # static files live beside the sources, in book/_static (NB: files in a top-level
    # _static/ would be added to every page by Jupyter Book; book/_static is not)
    html_static_path: [book/_static]
    html_css_files: [chasebook.css]
    # copied to the top of the site: favicon.ico, which a browser asks for on a page without
    # <link rel="icon"> (the landing redirect index.html); the pages link favicon.svg
    html_extra_path: [book/_extra]
    bibtex_bibfiles: [book/references.bib]
    bibtex_reference_style: author_year
    # pybtex's plain entries with author-year labels (tools/sphinxext), as the citations read
    bibtex_default_style: chasebook_author_year
    # OFFLINE: everything below replaces a CDN default by a file vendored into
    # book/_static/vendor by tools/vendor_static.py (paths relative to _static/).
    mathjax_path: vendor/mathjax/tex-chtml-full.js
    # an undefined TeX macro is an error (mjx-merror, which the browser test looks for),
    # not red text that is easy to miss
    mathjax3_config:
      tex:
        packages: {"[-]": [noundefined]}
    nb_ipywidgets_js:
      vendor/requirejs/require.js: {}
      # points the HTML manager at its vendored fonts; maps MathJax 2's Hub.Queue,
      # which the widgets call, to MathJax 3 (book/_static/chasebook-widgets.js)
      chasebook-widgets.js: {}
      vendor/jupyter-widgets/html-manager/embed-amd.js:
        # widget modules that are not built into the HTML manager would be fetched
        # from here (the default is a CDN); nothing is vendored there, so such a
        # widget fails with a local 404 that the browser test reports
        # (relative to the page; every page is one folder down, in book/)
        data-jupyter-widgets-cdn: ../_static/vendor/jupyter-widgets/cdn/
    html_show_sourcelink: true
    html_copy_source: true
    nb_merge_streams: true
    # Markdown that cells display (tables built by the chapters) is parsed as MyST, which
    # has tables; CommonMark, the default, has none.
    nb_render_markdown_format: myst

title: "Modeling and Optimal Control of Modified Space Structures — an executable edition"
author: "Reference edition of the 1992 Caltech thesis"
copyright: "2026"
only_build_toc_files: true
execute:
  execute_notebooks: "off"
html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  use_download_button: false
  use_multitoc_numbering: false
  home_page_in_navbar: true
  comments:
    hypothesis: false
    utterances: false
launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  thebe: false
  colab_url: ""
sphinx:
  local_extensions:
    offline_book: _ext
  extra_extensions:
    - sphinx-mathjax-offline
  config:
    nb_output_stderr: remove
    nb_render_markdown_format: myst
    html_show_sourcelink: false
    html_static_path: ["_static"]
    html_css_files: ["custom.css"]
    html_context:
      default_mode: light
    suppress_warnings: ["mystnb.unknown_mime_type"]
    myst_heading_anchors: 3
    html_theme_options:
      navigation_with_keys: false
      search_bar_text: "Search this book..."
      secondary_sidebar_items:
        "**": ["page-toc"]
        scorecard: []

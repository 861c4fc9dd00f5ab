# Table of contents (sphinx-external-toc, Jupyter Book 1 "jb-book" format).
# Paths are relative to the repository root and have no suffix.
format: jb-book
root: book/intro
parts:
  - caption: Chapters
    numbered: true
    chapters:
      - file: book/01_introduction
      - file: book/02_tabular_q
      - file: book/03_ngnet
      - file: book/04_argmax
      - file: book/05_chase_task
      - file: book/06_learning
      - file: book/07_q_function
      - file: book/08_reproduction_notes
      - file: book/09_deep_rl
  - caption: Back matter
    chapters:
      - file: book/06_appendix
      - file: book/notation
      - file: book/bibliography

"""The leg's geometry synthesis, before the pipeline: the reference leg
(``reference``), what every candidate is measured with (``leg``), and a leg
fitted to a patient (``patient_leg``: the stride, the sub-chains, their function
generation, the polish, the comparison page); needs scipy."""

; expect: 5:14 derived predicates are not stratified: `a`, `b` depend on each other through a negation
(define (domain blocks)
  (:requirements :derived-predicates :negative-preconditions)
  (:predicates (on ?x ?y) (a ?x) (b ?x))
  (:derived (a ?x) (not (b ?x)))
  (:derived (b ?x) (a ?x)))

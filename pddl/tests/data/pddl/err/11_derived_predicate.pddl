; expect: 4:4 unsupported: derived predicates (`:derived`)
(define (domain blocks)
  (:predicates (on ?x ?y) (above ?x ?y))
  (:derived (above ?x ?y) (on ?x ?y)))

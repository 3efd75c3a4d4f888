; expect: 4:39 expected a type (a name or `(either ...)`), found `)`
(define (domain blocks)
  (:requirements :typing)
  (:predicates (on ?x ?y - block ?z - )))
